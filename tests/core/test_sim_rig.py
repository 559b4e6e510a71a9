"""The hardware port, the simulated rig and the control loop (ROS-free)."""

from __future__ import annotations

import dataclasses as dc

from hpa_core.control_loop import ControlLoop
from hpa_core.controller import ControllerOutput
from hpa_core.hardware import DeviceLimits, HardwarePort
from hpa_core.setup_run import load_run
from hpa_core.sim_rig import SimulatedRig


def _rig(**sim):
    run = load_run("hold")
    sc = dc.replace(run.scenario, sim=dc.replace(run.scenario.sim, **sim)) if sim else run.scenario
    return run, SimulatedRig(run.rig, sc, run.loop)


def test_simulated_rig_is_a_hardware_port_with_the_rig_limits():
    run, rig = _rig()
    assert isinstance(rig, HardwarePort)
    assert rig.limits == DeviceLimits.from_rig(run.rig)
    assert rig.limits.Q_theta_max == run.rig.transformer.Q_max > 0


def test_disabled_rig_applies_no_flow():
    _, rig = _rig()
    rig.open()
    rig.write(1e-5, 1e-5)  # not enabled yet
    assert rig.command == (0.0, 0.0) and rig.ignored_writes == 1
    rig.enable()
    rig.write(1e-5, -1e-5)
    assert rig.command == (1e-5, -1e-5)
    rig.disable()
    assert rig.command == (0.0, 0.0)
    rig.write(1e-5, 1e-5)
    assert rig.command == (0.0, 0.0) and rig.ignored_writes == 2


def test_read_is_once_per_sample_and_stamped_when_delivered():
    _, rig = _rig(sensor_delay=2)
    rig.open()
    rig.enable()
    first = rig.read()
    assert rig.read() is first  # the noise is drawn once per sample
    for k in range(1, 4):
        rig.advance()
        m = rig.read()
        assert m.t == k * rig.dt  # stamped t_k, holding the values of t_(k-2)
    assert rig.k == 3


class _Ctrl:
    def __init__(self):
        self.calls = []

    def step(self, m, F_guide=(0.0, 0.0)):
        self.calls.append(F_guide)
        z = (0.0, 0.0)
        return ControllerOutput(t=m.t, Q_theta=1.0, Q_x=2.0, q_v=z, qd_v=z, V_L=(7.0, 8.0),
                                V_E=z, F_human=z, F_a=z, F_a_d=z, F_E1_hat=z, P_d=z,
                                P_tilde=z, Pd_dot=z, W=0.0, W_shape=0.0, W_fluid=0.0)

    def reset(self):
        self.calls.clear()


class _Guide:
    def __init__(self):
        self.V_L = []

    def step(self, m, V_L):
        from types import SimpleNamespace

        self.V_L.append(tuple(V_L))
        return SimpleNamespace(F_guide=(0.5, -0.5))

    def reset(self):
        pass


def test_control_loop_runs_guidance_then_controller_and_hands_V_L_over():
    _, rig = _rig()
    m = rig.read()
    g, c = _Guide(), _Ctrl()
    loop = ControlLoop(c, g)
    s0 = loop.step(m)
    s1 = loop.step(m)
    # a controller without locked_velocity (a baseline): guidance on the measured q̇, every sample
    assert g.V_L == [tuple(m.qd), tuple(m.qd)]
    assert c.calls == [(0.5, -0.5), (0.5, -0.5)]
    assert s0.Q == s1.Q == (1.0, 2.0) and s0.F_guide == (0.5, -0.5)
    # with locked_velocity: guidance gets this sample's V_L, before the controller's step
    c.locked_velocity = lambda meas: (3.0, 4.0)
    loop.step(m)
    assert g.V_L[-1] == (3.0, 4.0)
    # the separate-process path: guide() uses the V_L handed over from the last control()
    loop.control(m)
    loop.guide(m)
    assert g.V_L[-1] == (7.0, 8.0)
    open_loop = ControlLoop(None, g)
    assert open_loop.step(m).Q == (0.0, 0.0)
    assert g.V_L[-1] == tuple(m.qd)  # no controller: always q̇


def test_truth_row_names_are_fixed_and_match_values():
    """The ground-truth row has the fixed labels of truth_names(), one value per label."""
    from hpa_core.sim_rig import truth_names

    _, rig = _rig()
    rig.open()
    rig.enable()
    rig.write(1e-6, -2e-6)
    rig.advance()
    names, values = rig.truth_row()
    assert names == truth_names()
    assert len(values) == len(names)
    assert values[:len(rig.state)] == tuple(rig.state)
    assert values[-4:] == (1e-6, -2e-6, 1e-6, -2e-6)
