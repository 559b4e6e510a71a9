"""Input ranges and output limits of the core (issue 11): a bad number never becomes a flow."""

from __future__ import annotations

import math

from hpa_core.hardware import DeviceLimits, InputLimits, saturate
from hpa_core.sensors import Measurement
from hpa_core.setup_run import load_run, make_controller
from hpa_core.sim_rig import SimulatedRig


def test_device_limits_clamp_and_nan():
    run = load_run("hold")
    lim = DeviceLimits.from_rig(run.rig)
    assert lim.Q_theta_max == run.rig.transformer.Q_max
    # the valve's largest flow: full spool at the largest meter-in drop, above the rated flow
    assert lim.Q_x_max > run.rig.valve.Q_rated
    assert lim.clamp(1e12, -1e12) == (lim.Q_theta_max, -lim.Q_x_max)
    assert lim.clamp(math.nan, 1e-5) == (0.0, 1e-5)
    assert saturate(-math.inf, 2.0) == -2.0


def test_input_limits_from_the_rig():
    run = load_run("hold")
    lim = InputLimits.from_rig(run.rig)
    arm, s = run.rig.arm, run.rig.sensors
    assert lim.theta_range == (arm.theta_min - s.travel_margin_theta,
                               arm.theta_max + s.travel_margin_theta)
    assert lim.pressure_range[1] == run.rig.supply.P_relief + s.pressure_margin
    assert lim.force_max == s.force_range
    ok = lim.measurement_problem((0.0, 0.6), (0.1, 0.1), (1e6, 3e5, 2e6, 2e6), (10.0, 0.0, -5.0))
    assert ok is None
    assert "pitch position" in lim.measurement_problem((1e12, 0.6), (0.0, 0.0))
    assert "reach velocity" in lim.measurement_problem((0.0, 0.6), (0.0, 1e3))
    assert "pressure" in lim.measurement_problem((), (), (2e7,))
    assert "handle force" in lim.measurement_problem((), (), (), (1e12,))
    assert lim.measurement_problem((math.nan, 0.6), (0.0, 0.0)) is not None  # NaN fails too
    assert "guidance force" in lim.force_problem((1e12, 0.0), "guidance force")


def test_the_controller_saturates_its_flows_at_the_device_limits():
    run = load_run("amplify_sine")
    ctrl = make_controller(run)
    lim = DeviceLimits.from_rig(run.rig)
    # a huge handle force inside the float range: the unsaturated command is far beyond
    beyond = 0
    for k in range(200):
        F = 400.0 if (k // 20) % 2 else -400.0  # force steps: P_d steps through the lead
        out = ctrl.step(Measurement(k * 1e-3, (0.0, 0.6), (0.0, 0.0), (1e6, 3e5, 2e6, 2e6),
                                    (F, -F)))
        assert abs(out.Q_theta) <= lim.Q_theta_max and abs(out.Q_x) <= lim.Q_x_max
        assert out.flat()["Q_unsat_0"] == out.Q_unsat[0]
        beyond += (abs(out.Q_unsat[0]) > 1.01 * lim.Q_theta_max
                   or abs(out.Q_unsat[1]) > 1.01 * lim.Q_x_max)
    assert beyond > 0  # the lead demanded more than the devices deliver: logged, not sent


def test_the_rig_clamps_what_is_written_and_logs_both():
    run = load_run("hold")
    rig = SimulatedRig(run.rig, run.scenario, run.loop)
    rig.open()
    rig.enable()
    rig.write(1e12, math.nan)
    assert rig.written[0] == 1e12 and math.isnan(rig.written[1])
    assert rig.command == (rig.limits.Q_theta_max, 0.0) and rig.clamped_writes == 1
    rig.write(1e-6, -1e-6)
    assert rig.command == (1e-6, -1e-6) and rig.clamped_writes == 1
