"""The sample assembler (hpa_ros.assembler) on messages, without processes."""

from __future__ import annotations

from hpa_core.sensors import Measurement
from hpa_ros.assembler import RESEND, Sample, SampleAssembler
from hpa_ros.convert import guidance_force, measurement_to_msgs, ns_to_time
from hpa_ros.inputs import InputGate
from hpa_ros.topics import HANDLE_WRENCH, JOINT_STATES, PRESSURES

M = Measurement(0.0, (0.1, 0.5), (0.01, -0.02), (1e6, 0.0, 2e6, 1.5e6), (3.0, -4.0))


def msgs(ns):
    return dict(zip((JOINT_STATES, PRESSURES, HANDLE_WRENCH),
                    measurement_to_msgs(M, ns_to_time(ns), (0.0, 0.0)), strict=True))


def test_pairs_by_stamp_resends_and_drops_incomplete():
    a = SampleAssembler(InputGate())
    m0, m1, m2 = msgs(0), msgs(1_000_000), msgs(2_000_000)
    assert a.state(JOINT_STATES, m0[JOINT_STATES]) is None
    assert a.state(PRESSURES, m0[PRESSURES]) is None
    s = a.state(HANDLE_WRENCH, m0[HANDLE_WRENCH])
    assert isinstance(s, Sample) and s.ns == 0 and s.measurement.q == M.q
    assert s.F_guide == (0.0, 0.0)
    assert a.state(JOINT_STATES, m0[JOINT_STATES]) is RESEND and a.resent == 1
    a.state(JOINT_STATES, m1[JOINT_STATES])  # sample 1 never completes
    for t in (JOINT_STATES, PRESSURES):
        assert a.state(t, m2[t]) is None
    assert isinstance(a.state(HANDLE_WRENCH, m2[HANDLE_WRENCH]), Sample)
    assert a.incomplete == 1 and not a.pending
    assert a.state(PRESSURES, m1[PRESSURES]) is None  # older than the last sample
    assert a.gate.rejected[PRESSURES]["out_of_order"] == 1


def test_lockstep_waits_for_the_guidance_of_the_same_stamp():
    a = SampleAssembler(InputGate(), wait_guidance=True)
    m0 = msgs(0)
    for t in (JOINT_STATES, PRESSURES, HANDLE_WRENCH):
        assert a.state(t, m0[t]) is None
    s = a.guidance(guidance_force(ns_to_time(0), (1.5, -2.5)))
    assert isinstance(s, Sample) and s.F_guide == (1.5, -2.5)


def test_realtime_uses_the_latest_guidance_unless_stale():
    a = SampleAssembler(InputGate(), max_age_ns=5_000_000)
    a.guidance(guidance_force(ns_to_time(0), (1.0, 2.0)))
    m1, m9 = msgs(1_000_000), msgs(9_000_000)
    for t in (JOINT_STATES, PRESSURES):
        a.state(t, m1[t])
    assert a.state(HANDLE_WRENCH, m1[HANDLE_WRENCH]).F_guide == (1.0, 2.0)
    for t in (JOINT_STATES, PRESSURES):
        a.state(t, m9[t])
    assert a.state(HANDLE_WRENCH, m9[HANDLE_WRENCH]).F_guide == (0.0, 0.0)
    assert a.stale_guidance == 1


def test_lockstep_bound_keeps_a_backlog_taken_topic_by_topic():
    """A node behind a fast replay takes its inputs topic by topic in long runs: each topic
    in order, the samples complete in order; the lock-step bound loses none of them, the
    real-time bound (the newest wins) drops all but the last 64."""
    from hpa_ros.assembler import LOCKSTEP_MAX_PENDING, MAX_PENDING

    n = 200
    batch = [msgs(k * 1_000_000) for k in range(n)]
    for bound, want in ((LOCKSTEP_MAX_PENDING, n), (MAX_PENDING, MAX_PENDING)):
        a = SampleAssembler(InputGate(), max_pending=bound)
        out = [s.ns for t in (JOINT_STATES, PRESSURES, HANDLE_WRENCH) for m in batch
               if isinstance(s := a.state(t, m[t]), Sample)]
        assert len(out) == want and out == sorted(out)
        assert (a.incomplete == 0) == (want == n)
