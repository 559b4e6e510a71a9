"""The checker's expectations agree with the simulated rig (no ROS).

The sign convention of the flows is taken from the core, not assumed: a positive flow moves
its joint in the positive direction at Q/(A_1 J_A) and Q r_m/D_m. These tests drive the
simulated rig (the same object hpa-plant runs) open loop with the checker's test flows.
"""

from __future__ import annotations

import math

import pytest
from hpa_core.setup_run import load_run
from hpa_core.sim_rig import SimulatedRig
from hpa_driver_check.expect import load_expectation
from hpa_driver_check.tolerances import Tolerances


@pytest.fixture(scope="module")
def exp():
    return load_expectation("hold")


def _open_loop(Q: tuple[float, float], seconds: float) -> list:
    run = load_run("hold")
    rig = SimulatedRig(run.rig, run.scenario, run.loop)
    rig.open()
    rig.enable()
    out = []
    for _ in range(int(round(seconds / rig.dt))):
        out.append(rig.read())
        rig.write(*Q)
        rig.advance()
    return out


@pytest.mark.parametrize("joint", [0, 1])
@pytest.mark.parametrize("sign", [1, -1])
def test_a_test_flow_moves_the_joint_its_way_at_the_model_speed(exp, joint, sign):
    tol = Tolerances()
    q0 = (0.0, 0.65)  # the hold scenario's pose
    speed = (tol.test_speed_theta, tol.test_speed_x)
    flows = exp.flow_for_speed(q0, speed)
    Q = [0.0, 0.0]
    Q[joint] = sign * flows[joint]
    samples = _open_loop((Q[0], Q[1]), tol.move_time)
    half = samples[len(samples) // 2:]
    v = (half[-1].q[joint] - half[0].q[joint]) / (half[-1].t - half[0].t)
    assert v / (sign * speed[joint]) == pytest.approx(1.0, abs=0.1)
    # the other joint stays put
    other = 1 - joint
    assert abs(samples[-1].q[other] - samples[0].q[other]) < 1e-3
    # and the flow is well inside the device limits
    lim = (exp.limits.Q_theta_max, exp.limits.Q_x_max)[joint]
    assert abs(Q[joint]) < 0.2 * lim


def test_zero_flow_holds_and_the_pitch_actuator_carries_gravity(exp):
    samples = _open_loop((0.0, 0.0), 0.5)
    m = samples[-1]
    assert abs(m.q[0] - samples[0].q[0]) < 1e-3 and abs(m.q[1] - samples[0].q[1]) < 1e-3
    G = exp.gravity(m.q)[0]
    F = exp.actuator_force(m.q, m.pressures)[0] + exp.human_force(m.q, m.F_handle)[0]
    assert G > 50.0  # (m0_l0 + m_x x) g cos(theta): ~100 N m at the hold pose
    assert F / G == pytest.approx(1.0, abs=0.05)


def test_speed_per_flow_is_positive_over_the_travel(exp):
    lo, hi = exp.limits.theta_range
    for i in range(11):
        th = lo + (hi - lo) * i / 10
        k = exp.speed_per_flow((th, 0.65))
        assert k[0] > 0 and k[1] > 0 and math.isfinite(k[0])


def test_the_files_are_read_by_the_core_loader(tmp_path):
    f = tmp_path / "my_rig.yaml"
    f.write_text("/**:\n  ros__parameters:\n    loop:\n      rate: 500.0\n"
                 "    plant:\n      command_timeout: 0.1\n")
    e = load_expectation("hold", [f])
    assert e.control_rate == 500.0 and e.command_timeout == 0.1
    assert load_expectation("hold", overrides=["supply.P_relief:=9.0e6"]).limits.P_relief == 9.0e6
    from hpa_core.params import ConfigError
    with pytest.raises(ConfigError, match="arm.I_0"):
        load_expectation("hold", overrides=["arm.I_0:=-1.0"])
