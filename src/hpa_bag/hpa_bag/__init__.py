"""rosbag2-compatible MCAP recorder, player, recovery, bag-replay checks and analysis report."""
