"""Two lock-step runs of the same scenario record identical bag contents (issue: node suite).

Every data topic's messages (serialized CDR bytes, in order) must be equal between the runs.
Excluded: /diagnostics and /rosout (wall-clock rates and timings), /hpa/markers (latched,
published on a marker schedule) and /clock (the recorder may see a different subset of the
keep-last-1 clock stream). Log times are not compared: they are receive times.
"""

from __future__ import annotations

from hpa_analysis.columns import topic_names
from hpa_analysis.golden import KEEP_ROLES, copy_topics
from hpa_analysis.node_params import bag_parameters
from hpa_bag.reader import read_raw_messages

from .conftest import ROOT

DATA_TOPICS = ("/hpa/joint_states", "/hpa/pressures", "/hpa/handle_wrench", "/hpa/flow_command",
               "/hpa/controller_state", "/hpa/sim/ground_truth")


def record(procs, tmp_path, name):
    bag = tmp_path / name
    p = procs.start(name, ["bash", str(ROOT / "scripts/run_suite.sh"), "amplify_sine",
                           "--domain", procs.env["ROS_DOMAIN_ID"], "--record", str(bag),
                           "--logs", str(procs.log_dir / name),
                           "--", "-p", "loop.duration:=0.4"])
    assert p.wait(timeout=180) == 0, p.stderr()
    golden = tmp_path / f"golden_{name}" / "golden"
    copy_topics(bag, golden, [topic_names()[r] for r in KEEP_ROLES])
    out: dict = {"golden": [f.read_bytes() for f in sorted(golden.iterdir())],
                 "metadata": bag_parameters(bag)}
    for m in read_raw_messages(bag, topics=DATA_TOPICS):
        out.setdefault(m.topic, []).append(bytes(m.data))
    return out


def test_two_lockstep_runs_record_identical_bags(procs, tmp_path):
    a = record(procs, tmp_path, "run_a")
    b = record(procs, tmp_path, "run_b")
    golden_a, golden_b = a.pop("golden"), b.pop("golden")
    meta_a, meta_b = a.pop("metadata"), b.pop("metadata")
    assert set(a) == set(DATA_TOPICS), sorted(a)
    for topic in DATA_TOPICS:
        assert len(a[topic]) == 400, (topic, len(a[topic]))
        assert len(b[topic]) == 400, (topic, len(b[topic]))
        assert a[topic] == b[topic], topic
    # the recorded node parameters (custom_data) are the same, node by node
    assert sorted(meta_a) == sorted(meta_b)
    for node in meta_a:
        assert meta_a[node] == meta_b[node], node
    # scripts/make_golden.sh's copy of two recordings: byte-identical files (stamp order)
    assert golden_a == golden_b
