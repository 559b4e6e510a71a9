"""The command gate, the input checks and the parameter guard on messages, without processes."""

from __future__ import annotations

import math

from hpa_core.hardware import DeviceLimits, InputLimits
from hpa_core.sensors import Measurement
from hpa_core.setup_run import load_run
from hpa_ros.assembler import Sample, SampleAssembler
from hpa_ros.command_gate import UNNAMED_GRACE, CommandGate
from hpa_ros.convert import flow_command, guidance_force, measurement_to_msgs, ns_to_time
from hpa_ros.inputs import InputGate, ThrottledLog
from hpa_ros.param_guard import change_problem, is_safety
from hpa_ros.topics import HANDLE_WRENCH, JOINT_STATES, PRESSURES

RUN = load_run("hold")
LIM = DeviceLimits.from_rig(RUN.rig)
M = Measurement(0.0, (0.1, 0.6), (0.01, -0.02), (1e6, 3e5, 2e6, 1.5e6), (3.0, -4.0))


class Log:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(("warn", text))

    def error(self, text):
        self.lines.append(("error", text))

    def info(self, text):
        self.lines.append(("info", text))


def _msgs(ns, m=M):
    return dict(zip((JOINT_STATES, PRESSURES, HANDLE_WRENCH),
                    measurement_to_msgs(m, ns_to_time(ns), (0.0, 0.0)), strict=True))


def test_future_stamps_are_rejected_against_the_receivers_clock():
    g = InputGate(future_ns=20_000_000)
    a = SampleAssembler(g, limits=InputLimits.from_rig(RUN.rig))
    now = 10_000_000_000
    bad = _msgs(now + 2_000_000_000)
    assert a.state(JOINT_STATES, bad[JOINT_STATES], now_ns=now) is None
    assert g.rejected[JOINT_STATES]["future"] == 1
    ok = _msgs(now + 1_000_000)  # 1 ms ahead: within the tolerance, and not locked out
    for t in (JOINT_STATES, PRESSURES):
        a.state(t, ok[t], now_ns=now)
    assert isinstance(a.state(HANDLE_WRENCH, ok[HANDLE_WRENCH], now_ns=now), Sample)


def test_clock_jump_back_resets_the_order():
    g = InputGate(future_ns=20_000_000)
    a = SampleAssembler(g)
    late = _msgs(5_000_000_000)
    for t in (JOINT_STATES, PRESSURES, HANDLE_WRENCH):
        a.state(t, late[t], now_ns=5_000_000_000)
    early = _msgs(1_000_000)  # a restarted lock-step plant: its clock starts again at 0
    for t in (JOINT_STATES, PRESSURES):
        a.state(t, early[t], now_ns=1_000_000)
    assert isinstance(a.state(HANDLE_WRENCH, early[HANDLE_WRENCH], now_ns=1_000_000), Sample)
    assert g.clock_jumps >= 1


def test_out_of_range_inputs_are_rejected_with_the_quantity():
    log = Log()
    g = InputGate(logger=log)
    a = SampleAssembler(g, limits=InputLimits.from_rig(RUN.rig))
    huge = Measurement(0.0, (1e12, 0.6), M.qd, (1e12, 0, 0, 0), (1e12, 0.0))
    m = _msgs(1_000, huge)
    for t in (JOINT_STATES, PRESSURES, HANDLE_WRENCH):
        assert a.state(t, m[t]) is None
    assert all(g.rejected[t]["out_of_range"] == 1 for t in (JOINT_STATES, PRESSURES,
                                                              HANDLE_WRENCH))
    assert any("pitch position 1e+12 rad" in text for _, text in log.lines)
    # throttled per topic and reason: three topics give three lines
    assert len(log.lines) == 3
    assert ("rejected out_of_range", "3") in g.key_values()


def test_guidance_is_ignored_unless_enabled_and_lost_after_the_window():
    g = InputGate()
    a = SampleAssembler(g, guidance=False)
    a.guidance(guidance_force(ns_to_time(0), (1e12, 0.0)))
    assert g.rejected["guidance_force"]["disabled"] == 1
    b = SampleAssembler(InputGate(), guidance=True, max_age_ns=10_000_000,
                        limits=InputLimits.from_rig(RUN.rig))
    b.guidance(guidance_force(ns_to_time(0), (1e12, 0.0)))  # beyond any actuator force
    assert b.gate.rejected["guidance_force"]["out_of_range"] == 1
    b.guidance(guidance_force(ns_to_time(0), (5.0, 1.0)))
    for k, expect in ((1, (5.0, 1.0)), (10, (5.0, 1.0)), (11, (0.0, 0.0)), (30, (0.0, 0.0))):
        m = _msgs(k * 1_000_000)
        for t in (JOINT_STATES, PRESSURES):
            b.state(t, m[t])
        s = b.state(HANDLE_WRENCH, m[HANDLE_WRENCH])
        assert s.F_guide == expect, k
    assert b.guidance_lost and b.guidance_losses == 1


def test_command_gate_clamps_rejects_and_goes_safe_on_a_second_publisher():
    log = Log()
    g = InputGate(logger=log, future_ns=20_000_000)
    c = CommandGate(g, LIM, source="/hpa/controller", timeout=0.05, logger=log)
    now = 1_000_000_000
    assert c.offer(flow_command(ns_to_time(now), 1e-5, -1e-5), now_ns=now) == (1e-5, -1e-5)
    over = 1.5 * LIM.Q_theta_max  # beyond the limit but within the reject factor: clamped
    assert c.offer(flow_command(ns_to_time(now + 1), over, 0.0), now_ns=now) == (
        LIM.Q_theta_max, 0.0)
    assert c.clamped == 1
    assert c.offer(flow_command(ns_to_time(now + 2), 1e12, 0.0), now_ns=now) is None
    assert g.rejected["flow_command"]["out_of_range"] == 1
    assert c.offer(flow_command(ns_to_time(now + 3), math.nan, 0.0), now_ns=now) is None
    assert c.offer(flow_command(ns_to_time(now + 2_000_000_000), 0.0, 0.0), now_ns=now) is None
    assert g.rejected["flow_command"]["future"] == 1
    # the graph shows a second publisher: safe state, zero flow, ERROR
    c.update_sources([("/hpa/controller", "01"), ("/hpa/intruder", "02")])
    assert c.safe and c.status()[0] == b"\x02"
    assert c.offer(flow_command(ns_to_time(now + 4), 1e-5, 1e-5), now_ns=now) == (0.0, 0.0)
    assert c.current() == (0.0, 0.0)
    assert g.rejected["flow_command"]["foreign_source"] == 1
    assert any(kind == "error" and "/hpa/intruder" in text for kind, text in log.lines)
    c.update_sources([("/hpa/controller", "01")])
    assert not c.safe
    # an endpoint not yet named in the graph (discovery): within the grace it may be the
    # source while the source is absent; once the source is there it is foreign at once
    unnamed = ("_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_", "03")
    c.update_sources([unnamed])
    assert not c.safe and UNNAMED_GRACE > 0
    c.update_sources([("/hpa/controller", "01"), unnamed])
    assert c.safe and "gid 03" in c.foreign[0]
    c.update_sources([("/hpa/controller", "01"), ("/hpa/controller", "03")])  # restarted
    assert not c.safe


def test_watchdog_runs_on_the_receive_time():
    g = InputGate()
    c = CommandGate(g, LIM, timeout=0.05)
    stamp_far_past = 1  # the stamp does not matter to the watchdog, the receive time does
    c.offer(flow_command(ns_to_time(stamp_far_past), 1e-5, 0.0))
    t = c.received
    assert c.current(t + 0.01) == (1e-5, 0.0)
    assert c.current(t + 0.06) == (0.0, 0.0) and c.watchdog_trips == 1


def test_parameter_guard_rules():
    assert is_safety("controller.rho") and is_safety("plant.command_timeout")
    assert not is_safety("scenario.operator.amplitude") and not is_safety("plant.marker_rate")
    assert "read-only" in change_problem("controller.rho", 7.0, 1000.0, 0.0)
    assert change_problem("controller.rho", 7.0, 7.5, 0.1) is None
    assert "envelope" in change_problem("controller.rho", 7.0, 9.0, 0.1)
    assert change_problem("plant.command_timeout", 0.05, 0.01, 0.0) is None  # shorter: safer
    assert change_problem("plant.command_timeout", 0.05, 10.0, 0.0) is not None
    assert change_problem("controller.lag_compensation", True, False, 0.5) is not None


def test_throttled_log_counts_the_suppressed_lines():
    log = Log()
    t = ThrottledLog(log, period=60.0)
    assert t.warning(("a", "x"), "one") and not t.warning(("a", "x"), "two")
    assert t.warning(("b", "x"), "other key")
    assert len(log.lines) == 2


def test_safety_parameters_come_from_the_schema_flag_alone():
    """One list: the guard's safety set is exactly the schema's ``safety`` flag."""
    from hpa_core.loader import known_specs
    from hpa_ros.param_guard import safety_names

    flagged = {n for n, s in known_specs().items() if s.safety}
    assert safety_names() == flagged
    # whole sections (@safety_section) and single fields (safety=True) both count
    assert {"controller.rho", "controller.model_error.inertia", "sensors.force_range",
            "transformer.Q_max", "arm.theta_max", "plant.command_source"} <= flagged
    assert not flagged & {"arm.I_0", "loop.duration", "plant.marker_rate"}


def test_source_guard_pins_the_first_publisher_and_never_an_intruder():
    from hpa_ros.sources import SourceGuard

    log = Log()
    g = SourceGuard("joint_states", "", log, "no command")
    g.update([], now=0.0)
    assert not g.safe and g.source == ""
    g.update([("/hpa/plant", "01")], now=0.1)
    assert g.source == "/hpa/plant" and not g.safe
    g.update([("/hpa/plant", "01"), ("/hpa/intruder", "02")], now=0.2)
    assert g.safe and "/hpa/intruder" in g.cause() and "joint_states" in g.cause()
    assert any(k == "error" and "/hpa/intruder" in t for k, t in log.lines)
    # the source leaves while the intruder stays: the intruder never becomes the source
    g.update([("/hpa/intruder", "02")], now=0.3)
    assert g.safe and g.source == "/hpa/plant"
    g.update([], now=0.4)  # nobody: the next first publisher is the source
    assert not g.safe
    g.update([("/hpa/driver", "03")], now=0.5)
    assert g.source == "/hpa/driver" and not g.safe and g.safe_entries == 1
    # two different nodes at once with none pinned: no first one, safe until one is left
    h = SourceGuard("pressures")
    h.update([("/hpa/a", "01"), ("/hpa/b", "02")], now=0.0)
    assert h.safe and h.source == ""
    h.update([("/hpa/b", "02")], now=0.1)
    assert not h.safe and h.source == "/hpa/b"
    # a configured name pins the source; a restarted source (new gid, same name) is the source
    c = SourceGuard("guidance_force", "/hpa/guidance")
    c.update([("/hpa/guidance", "01"), ("/hpa/guidance", "04")], now=0.0)
    assert not c.safe
    c.update([("/hpa/other", "05")], now=0.1)
    assert c.safe


def test_a_skewed_stream_is_named_instead_of_starving_the_loop_silently():
    g = InputGate(future_ns=20_000_000)
    b = SampleAssembler(g)
    base = 1_000_000_000
    for k in range(3):  # normal samples complete
        m = _msgs(base + k * 1_000_000)
        for t in (JOINT_STATES, PRESSURES):
            assert b.state(t, m[t], now_ns=base + k * 1_000_000) is None
        assert isinstance(b.state(HANDLE_WRENCH, m[HANDLE_WRENCH], now_ns=base + k * 1_000_000),
                          Sample)
    assert b.pairing_problem(0.05) is None
    # handle_wrench now stamped 15.5 ms ahead (inside the future tolerance, off the sample
    # grid): nothing pairs any more
    for k in range(3, 20):
        ns = base + k * 1_000_000
        m, w = _msgs(ns), _msgs(ns + 15_500_000)
        for t in (JOINT_STATES, PRESSURES):
            assert b.state(t, m[t], now_ns=ns) is None
        assert b.state(HANDLE_WRENCH, w[HANDLE_WRENCH], now_ns=ns) is None
    import time as _time

    problem = b.pairing_problem(0.05, now=_time.monotonic() + 1.0)
    assert problem is not None and "handle_wrench" in problem and "+15.500 ms" in problem


def test_a_joint_states_frame_other_than_the_base_is_rejected_and_counted():
    g = InputGate()
    b = SampleAssembler(g)
    m = _msgs(1_000_000_000)
    m[JOINT_STATES].header.frame_id = "world"
    assert b.state(JOINT_STATES, m[JOINT_STATES]) is None
    assert g.rejected[JOINT_STATES]["frame"] == 1
