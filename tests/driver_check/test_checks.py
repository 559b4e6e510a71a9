"""The verdicts, without ROS: an ideal driver passes every check, each fault fails its own.

The records come from :mod:`.fake` (a synthetic run along the runner's timeline).
"""

from __future__ import annotations

import dataclasses as dc

import pytest
from hpa_driver_check.checks import CHECKS, evaluate
from hpa_driver_check.expect import load_expectation
from hpa_driver_check.records import Endpoint
from hpa_driver_check.report import FAIL, PASS, SKIP
from hpa_driver_check.tolerances import Tolerances

from .fake import Faults, run


@pytest.fixture(scope="module")
def exp():
    return load_expectation("hold")


@pytest.fixture(scope="module")
def tol():
    return Tolerances()


def verdicts(exp, tol, faults=None, g=None):
    g = g if g is not None else run(exp, tol, faults)
    return {r.id: r for r in evaluate(g, exp, tol)}


def failed(res):
    return sorted(k for k, r in res.items() if r.status == FAIL)


def test_an_ideal_driver_passes_every_check(exp, tol):
    res = verdicts(exp, tol)
    assert list(res) == list(CHECKS)
    assert {k: r.status for k, r in res.items()} == dict.fromkeys(CHECKS, PASS), \
        {k: (r.measured, r.detail) for k, r in res.items() if r.status != PASS}
    assert res["direction"].values["ratios"]["pitch+"] == pytest.approx(1.0, abs=0.1)
    assert 0.04 < res["watchdog"].values["stop_delay_s"]["pitch"] < 0.12


# every fault: exactly the check of its class fails
FAULTS = [
    ("rate", Faults(rate=500.0)),
    ("jitter", Faults(gap_every=15, gap=0.006)),  # blocks 6 ms every 15 samples
    ("jitter", Faults(jitter=0.9e-3)),  # late ticks that catch up: within the limit ...
    ("monotonic", Faults(backwards_every=100)),
    ("continuity", Faults(dies=True)),
    ("names", Faults(names=False)),
    ("finite", Faults(nan_every=50)),
    ("frame", Faults(frame="base_link")),
    ("clock", Faults(clock_offset=-1.0)),
    ("gravity", Faults(pressure_scale=1e-5)),
    ("zero_hold", Faults(drift=0.003)),
    ("direction", Faults(pitch_sign=-1)),
    ("watchdog", Faults(watchdog=False)),
    ("single_source", Faults(single_source=False)),
    ("lifecycle", Faults(lifecycle=False)),
    ("inactive_hold", Faults(inactive_moves=True)),
]


@pytest.mark.parametrize(("check", "faults"), FAULTS, ids=[c for c, _ in FAULTS])
def test_each_fault_fails_exactly_its_check(exp, tol, check, faults):
    if faults.jitter:  # ... of 5 ms, but not of 0.5 ms
        tol = dc.replace(tol, jitter_limit=0.5e-3)
    res = verdicts(exp, tol, faults)
    assert failed(res) == [check], {k: (r.measured, r.detail) for k, r in res.items()
                                    if r.status != PASS}


def test_one_stall_fails_nothing(exp, tol):
    """A 60 ms stall (this VM stalls 30-60 ms a few times a minute) is absorbed by the
    medians and percentiles."""
    res = verdicts(exp, tol, Faults(stall=0.06))
    assert failed(res) == []
    assert res["rate"].values["delivered"] < 0.99  # the stall is seen, not fatal


def test_types_catches_wrong_types_and_two_publishers(exp, tol):
    g = run(exp, tol)
    g.publishers["handle_wrench"] = [Endpoint("/hpa/plant", "sensor_msgs/msg/JointState", True)]
    g.publishers["joint_states"].append(Endpoint("/hpa/other", "sensor_msgs/msg/JointState",
                                                 False))
    r = verdicts(exp, tol, g=g)["types"]
    assert r.status == FAIL
    assert "handle_wrench: sensor_msgs/msg/JointState" in r.detail
    assert "2 publishers" in r.detail and "best-effort" in r.detail
    g.command_subscribers = []
    assert "does not subscribe" in verdicts(exp, tol, g=g)["types"].detail


def test_wrong_names_skip_the_value_checks_instead_of_failing_them(exp, tol):
    res = verdicts(exp, tol, Faults(names=False))
    for cid in ("gravity", "zero_hold", "direction", "watchdog", "single_source",
                "inactive_hold"):
        assert res[cid].status == SKIP, (cid, res[cid])
    assert "theta" in res["names"].detail


def test_pressures_beyond_relief_fail_the_range(exp, tol):
    g = run(exp, tol)
    rec = g.pressures[5]
    g.pressures[5] = dc.replace(rec, P=(rec.P[0], rec.P[1], 2.0e7, rec.P[3]))
    r = verdicts(exp, tol, g=g)["pressure_range"]
    assert r.status == FAIL and "reach_motor_a" in r.detail


def test_an_empty_command_source_fails_single_source(exp, tol):
    g = run(exp, tol)
    g.driver_params["plant.command_source"] = ""
    assert verdicts(exp, tol, g=g)["single_source"].status == FAIL


def test_phases_that_could_not_run_are_skipped_with_the_reason(exp, tol):
    g = run(exp, tol)
    g.skipped["lifecycle"] = "/hpa/plant serves no lifecycle services"
    g.transitions.clear()
    res = verdicts(exp, tol, g=g)
    assert res["lifecycle"].status == SKIP and "no lifecycle" in res["lifecycle"].detail
    assert res["inactive_hold"].status == SKIP


def test_tight_tolerances_fail_an_ideal_driver(exp, tol):
    """The limits are real: tightened below what the fake shows, its checks fail."""
    tight = dc.replace(tol, jitter_limit=0.0, watchdog_margin=0.0, direction_min=1.5,
                       gravity_min=1.2, clock_tolerance=1e-4)
    res = verdicts(exp, tight, Faults(jitter=1e-4, age=0.003))
    assert {"jitter", "watchdog", "direction", "gravity", "clock"} <= set(failed(res))
