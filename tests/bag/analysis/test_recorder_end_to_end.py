"""The end-to-end recorder benchmark's harness, run at a low rate: nothing published is lost.

Two real processes (a publisher of the suite's five per-sample messages and ``hpa-record``);
every message published must be in the bag and the recorder must count no drop, DDS loss or
sequence gap. 2000 msg/s is twice the suite's per-sample message rate of the sensor topics and
far below the ~30 000 msg/s the benchmark sustains here (docs/benchmarks.md), so a failure is
a loss, not a slow machine.
"""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.integration


def test_recorder_keeps_every_message_of_a_2k_per_second_stream(ros_env, monkeypatch):
    from hpa_analysis.bench_recorder import TOPICS, ladder

    for k, v in ros_env.items():
        monkeypatch.setenv(k, v)
    res = ladder([2000.0], 1.5, int(ros_env["ROS_DOMAIN_ID"]), serialize=True)
    (row,) = res["rows"]
    assert row["published"] >= 2500  # the publisher really ran (1.5 s at 2 kHz, minus stalls)
    assert row["written"] == row["published"], row
    assert row["missing"] == 0 and row["recorder_counters"] == {
        "dropped": 0, "lost_dds": 0, "sequence_gaps": 0}
    assert res["zero_loss_max_msg_per_s"] > 0
    assert len(TOPICS) == 5
