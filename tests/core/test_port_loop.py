"""The in-process loop (hpa_core.port_loop): PortLoop on a hardware port, TickStats accounting."""

from __future__ import annotations

from hpa_core.control_loop import ControlLoop
from hpa_core.hardware import HardwarePort
from hpa_core.port_loop import PortLoop, TickStats
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.sim_rig import SimulatedRig
from hpa_core.simulator import simulate


def test_port_loop_on_the_simulated_rig_is_simulate():
    """read -> guidance + controller -> write through the port reproduces simulate() exactly."""
    run = load_run("guide_circle")
    ref = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run), duration=0.2)
    rig = SimulatedRig(run.rig, run.scenario, run.loop)
    assert isinstance(rig, HardwarePort)
    seen = []
    pl = PortLoop(rig, ControlLoop(make_controller(run), make_guidance(run)), rig.dt,
                  on_step=lambda m, s: seen.append((m.t, s.Q)))
    rig.open()
    rig.enable()
    for k in range(len(ref.t)):
        assert rig.state[0] == ref["theta"][k] and rig.state[1] == ref["x"][k]
        step = pl.tick(now=k * rig.dt)
        assert step.Q == (ref["Q_theta_cmd"][k], ref["Q_x_cmd"][k])
        assert rig.command == step.Q  # written before on_step ran
        rig.advance()
    assert len(seen) == len(ref.t) and seen[3][0] == 3 * rig.dt
    assert pl.stats.ticks == len(ref.t) and pl.stats.late == 0 and pl.stats.missed == 0


def test_disabled_port_applies_nothing():
    run = load_run("amplify_sine")
    rig = SimulatedRig(run.rig, run.scenario, run.loop)
    rig.open()
    pl = PortLoop(rig, ControlLoop(make_controller(run)), rig.dt)
    pl.tick()
    assert rig.command == (0.0, 0.0) and rig.ignored_writes == 1


def test_tick_stats_count_late_and_missed_ticks():
    s = TickStats(0.001)
    for t in (0.0, 0.001, 0.0021, 0.0038, 0.0040, 0.0080, 0.0090):
        s.begin(t)
        s.end(1e-4)
    # slots 0, 1, 2 on time; 0.0038 serves slot 3, 0.8 periods late; 0.0040 slot 4;
    # 0.008: slots 5, 6, 7 went by without a tick; 0.009 on time
    assert s.ticks == 7
    assert s.missed == 3
    assert s.late == 1
    assert abs(s.on_time_fraction - 6 / 10) < 1e-12
    mean, mx, n = s.window()
    assert n == 7 and abs(mean - 1e-4) < 1e-12 and mx == 1e-4
    assert s.window() == (0.0, 0.0, 0)
