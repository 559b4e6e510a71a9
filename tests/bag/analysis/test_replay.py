"""Bag-replay regression tests: the golden bags replayed through the controller.

* core replay of every golden bag is bit-exact;
* a perturbed controller gain makes the core replay fail, and the report says where;
* the configuration can come from the recorded parameters or from the scenario files;
* an incomplete bag cannot be replayed (exit 2);
* ROS replay (real hpa-controller + hpa-play) of one golden bag agrees within tolerance.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hpa_analysis.golden import check_golden
from hpa_analysis.node_params import bag_parameters
from hpa_analysis.replay import DEFAULT_ROS_TOLERANCE, main
from hpa_analysis.runconfig import resolve
from hpa_bag.reader import BagReader
from hpa_bag.writer import BagWriter
from hpa_core.loader import parse_override

from ..conftest import tool

ROOT = Path(__file__).resolve().parents[3]
GOLDEN = ROOT / "tests" / "golden"
GOLDEN_BAGS = sorted(p for p in GOLDEN.iterdir() if (p / "metadata.yaml").is_file())
AMPLIFY = GOLDEN / "amplify_sine_1s"
HPA_REPLAY = tool("hpa-replay-check", "hpa_analysis.replay")


def run_json(capsys, *args: str) -> tuple[int, dict]:
    rc = main([*map(str, args), "--json"])
    out = capsys.readouterr().out.strip().splitlines()
    return rc, json.loads(out[-1])


def test_golden_bags_are_there_small_and_complete():
    names = {p.name for p in GOLDEN_BAGS}
    assert {"amplify_sine_1s", "hold_300ms", "guide_circle_250ms"} <= names, names
    total = sum(f.stat().st_size for p in GOLDEN_BAGS for f in p.iterdir())
    assert total < 1_200_000, f"golden bags take {total} bytes"
    for bag in GOLDEN_BAGS:
        assert check_golden(bag) == [], bag
        params = bag_parameters(bag)
        assert "/hpa/controller" in params and "/hpa/plant" in params, sorted(params)


@pytest.mark.parametrize("bag", GOLDEN_BAGS, ids=lambda p: p.name)
def test_core_replay_of_golden_bag_is_bit_exact(capsys, bag):
    rc, res = run_json(capsys, bag)
    assert rc == 0, res
    assert res["passed"] and res["error"] is None
    assert res["tolerance"] == 0.0
    assert res["mismatched_values"] == 0 and res["max_rel_diff"] == 0.0
    n = res["samples"]
    assert n > 0 and res["compared_states"] == n and res["compared_flows"] == n
    assert res["recorded_missing"] == 0 and res["replay_missing"] == 0
    assert res["timing_mode"] == "lockstep"
    assert res["config_source"].startswith("parameters recorded in the bag")


def test_core_replay_cli_prints_ok():
    p = subprocess.run([*HPA_REPLAY, str(GOLDEN / "hold_300ms")], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "OK (bit-exact)" in p.stdout
    assert "300 samples, 300 controller_state and 300 flow_command" in p.stdout


@pytest.mark.parametrize("override, field", [
    ("controller.shape_gain:=[12.0, 0.0, 0.0, 22.6]", None),   # a real gain change
    ("controller.rho:=7.000000001", None),                       # 1e-10 relative
    ("controller.lambda_p_theta:=1.01e-10", "Q_theta"),          # acts on the pitch flow first
])
def test_perturbed_gain_makes_core_replay_fail(capsys, override, field):
    rc, res = run_json(capsys, AMPLIFY, "-p", override)
    assert rc == 1, res
    assert not res["passed"] and res["error"] is None
    first = res["first_mismatch"]
    assert first is not None and first["index"] >= 0
    assert first["stamp_ns"] == first["index"] * 1_000_000  # lock-step stamps, 1 kHz
    assert first["recorded"] != first["replayed"] and first["abs_diff"] > 0
    if field:
        assert first["field"] == field and first["index"] == 0
    assert res["mismatched_values"] > 0 and res["fields_differing"]


def test_mismatch_text_names_sample_stamp_field_and_difference():
    p = subprocess.run([*HPA_REPLAY, str(AMPLIFY), "-p", "controller.lambda_p_x:=2.2e-12"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 1, p.stdout + p.stderr
    line = next(ln for ln in p.stdout.splitlines() if "first differ" in ln)
    assert "sample 0" in line and "stamp 0 ns" in line and "field Q_x" in line
    assert "recorded" in line and "replayed" in line and "difference" in line


def test_tolerance_option_accepts_tiny_perturbation(capsys):
    # 1e-12 relative on a gain moves the outputs by far less than 1e-6 of their scale
    rc, res = run_json(capsys, AMPLIFY, "-p", "controller.rho:=7.000000000007",
                       "--tolerance", "1e-6")
    assert rc == 0, res
    assert 0.0 < res["max_rel_diff"] <= 1e-6


def test_configuration_from_scenario_files(tmp_path, capsys):
    """Without recorded parameters the scenario files (+ the run's -p) reproduce the run."""
    reader = BagReader(AMPLIFY)
    assert "hpa.parameters" in reader.metadata["custom_data"]
    plain = tmp_path / "plain"  # the same messages, no stored parameters
    with BagWriter(plain) as out:
        for name, info in reader.topics.items():
            out.add_topic(name, info.type_name, qos_profiles=info.offered_qos_profiles,
                          type_hash=info.type_hash, schema_text=info.schema)
        for raw in reader.read_raw():
            out.write(raw.topic, raw.data, raw.log_time_ns)
    assert bag_parameters(plain) == {}
    rc, res = run_json(capsys, plain)
    assert rc == 2 and "--scenario" in res["error"]
    rc, res = run_json(capsys, plain, "--scenario", "amplify_sine", "-p",
                       "loop.duration:=1.0")
    assert rc == 0, res
    assert res["timing_mode"] == "lockstep"  # detected from the stamps
    assert res["config_source"].startswith("scenario files")


def test_recorded_parameters_resolve_like_the_nodes():
    rc = resolve(BagReader(GOLDEN / "guide_circle_250ms"))
    assert rc.kind == "passive" and rc.mode == "lockstep"
    assert rc.run.scenario.name == "guide_circle" and rc.run.loop.duration == 0.25
    assert rc.run.loop.guidance and rc.guidance is not None
    assert rc.guidance.flywheel_init == "charged"  # the scenario's override of guidance.yaml
    rc2 = resolve(BagReader(AMPLIFY), overrides=["controller.rho:=3.5", "controller.kind:=baseline"])
    assert rc2.run.controller.rho == 3.5 and rc2.kind == "baseline"
    assert parse_override("a.b:=[1, 2]") == ("a.b", [1, 2])
    with pytest.raises(ValueError):
        parse_override("no-separator")


def _copy_bag(reader, path, keep):
    """A copy of ``reader``'s bag at ``path`` with the raw messages ``keep(raw)`` accepts."""
    with BagWriter(path, custom_data=dict(reader.metadata["custom_data"])) as out:
        for name, info in reader.topics.items():
            out.add_topic(name, info.type_name, qos_profiles=info.offered_qos_profiles,
                          type_hash=info.type_hash, schema_text=info.schema)
        for raw in reader.read_raw():
            if keep(raw):
                out.write(raw.topic, raw.data, raw.log_time_ns)
    return path


def _drop_nth(topic, lost):
    """A ``keep`` for :func:`_copy_bag`: drops the messages of ``topic`` numbered in ``lost``."""
    n = {"count": 0}

    def keep(raw):
        if raw.topic != topic:
            return True
        n["count"] += 1
        return not lost(n["count"])
    return keep


def test_incomplete_inputs_cannot_be_replayed(tmp_path, capsys):
    reader = BagReader(AMPLIFY)
    # the recorder "lost" one pressure message
    cut = _copy_bag(reader, tmp_path / "cut", _drop_nth("/hpa/pressures", lambda n: n == 300))
    rc, res = run_json(capsys, cut)
    assert rc == 2, res
    assert "incomplete" in res["error"] and "/hpa/pressures" in res["error"]

    # a topic that stops being recorded mid-bag is a hole, not a cut end, even though no
    # complete sample follows: the answers go on after it
    tail = _copy_bag(reader, tmp_path / "tail",
                     _drop_nth("/hpa/handle_wrench", lambda n: n >= 600))
    rc, res = run_json(capsys, tail)
    assert rc == 2 and "incomplete" in res["error"] and "/hpa/handle_wrench" in res["error"], res


def test_a_bag_cut_inside_its_last_sample_replays_up_to_the_cut(tmp_path, capsys):
    """A recorder killed between a sample's inputs (the plant) and its answer (the
    controller) can leave the answer in the bag without the inputs: the end of the bag, not
    a hole. The replay stops before that sample, bit-exact, and says so on stderr."""
    reader = BagReader(AMPLIFY)

    def stamp_ns(raw):
        st = reader.deserialize(raw).header.stamp
        return st.sec * 1_000_000_000 + st.nanosec

    stamps = sorted({stamp_ns(raw) for raw in reader.read_raw() if raw.topic == "/hpa/joint_states"})
    last = stamps[400]
    def keep(raw):  # the bag ends inside sample 400: its answer, not its wrench
        if not raw.topic.startswith("/hpa/") or raw.topic == "/hpa/markers":
            return True
        ns = stamp_ns(raw)
        return ns < last or (ns == last and raw.topic != "/hpa/handle_wrench")

    cut = _copy_bag(reader, tmp_path / "cut", keep)
    rc = main([str(cut), "--json"])
    cap = capsys.readouterr()
    res = json.loads(cap.out.strip().splitlines()[-1])
    assert rc == 0 and res["passed"], res
    assert res["samples"] == 400, res
    assert res["cut_at_ns"] == last, res
    assert f"the bag ends inside the sample stamped {last} ns" in cap.err


def test_unreadable_bag_is_a_usage_error(tmp_path, capsys):
    rc, res = run_json(capsys, tmp_path / "nothing")
    assert rc == 2 and res["error"]


@pytest.mark.integration
def test_ros_replay_of_golden_bag_within_tolerance(ros_env, tmp_path):
    p = subprocess.run([*HPA_REPLAY, str(AMPLIFY), "--mode", "ros", "--json",
                        "--logs", str(tmp_path / "logs")],
                       env=ros_env, capture_output=True, text=True, timeout=150)
    assert p.returncode == 0, p.stdout + p.stderr
    res = json.loads(p.stdout.strip().splitlines()[-1])
    assert res["passed"] and res["mode"] == "ros"
    assert res["tolerance"] == DEFAULT_ROS_TOLERANCE
    assert res["samples"] == 1000 and res["compared_states"] == 1000
    assert res["replay_missing"] == 0
    assert res["max_rel_diff"] <= DEFAULT_ROS_TOLERANCE
    params = (tmp_path / "logs" / "controller_params.yaml").read_text()
    assert "rho: 7.0" in params
    # the node ran in its own namespace, not in /hpa
    assert "hpa_replay_" in (tmp_path / "logs" / "controller.err").read_text()
    print(f"ros replay: max deviation {res['max_rel_diff']} of scale", file=sys.stderr)


@pytest.mark.integration
def test_ros_replay_faster_than_the_node_loses_nothing(ros_env, tmp_path):
    """Played at 20x, the node falls hundreds of samples behind: every one still arrives.

    The lock-step inputs keep all (``hpa_ros.topics.LOCKSTEP_INPUT_QOS``) and the player's
    history is as deep as the bag; with depth-100 histories this run lost samples and
    differed from sample 6 on (measured before the change).
    """
    p = subprocess.run([*HPA_REPLAY, str(AMPLIFY), "--mode", "ros", "--json", "--rate", "20"],
                       env=ros_env, capture_output=True, text=True, timeout=150)
    assert p.returncode == 0, p.stdout + p.stderr
    res = json.loads(p.stdout.strip().splitlines()[-1])
    assert res["passed"] and res["replay_missing"] == 0 and res["compared_states"] == 1000
