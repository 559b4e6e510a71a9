"""ROS 2 command-line tools for bags (see ``docs/bags.md``).

- :class:`hpa_bag_tools.recording.Recorder` (``hpa-record``, :mod:`hpa_bag_tools.recorder`): record
  topics into a bag (:mod:`hpa_bag_tools.topics`: which ones).
- :class:`hpa_bag_tools.player.Player` (``hpa-play``): publish a bag again.
- :mod:`hpa_bag_tools.node_params`: the node parameters ``hpa-record`` stores in a bag.

Storage (writing, reading, recovering bags) is :mod:`hpa_bag`; the HPA analysis of a bag is
:mod:`hpa_analysis`.
"""
