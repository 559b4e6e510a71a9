"""ROS-free closed-loop simulator: the simulated rig driven by the control loop.

The loop runs at the control rate dt = 1/``loop.rate``. At sample k (t_k = k dt):

1. ``m = rig.read()``: the :class:`hpa_core.sim_rig.SimulatedRig` samples the plant (noise,
   quantization, ``sim.sensor_delay`` FIFO), stamped t_k;
2. ``step = control.step(m)``: the :class:`hpa_core.control_loop.ControlLoop` runs the guidance
   (when given; V_L from the controller's previous output, q̇ before the first) and then the
   controller;
3. ``rig.write(*step.Q)``; the true state and forces at t_k are recorded; ``rig.advance()``
   integrates ``sim.substeps`` RK4 substeps with the command held to t_{k+1}.

The ``hpa-plant`` node drives the same rig object and the controller and guidance nodes the
same loop object, so a lock-step run of the node suite is bit-identical to this function.
The result holds numpy arrays of every plant state, input and output at each sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .config import LoopParams, RigConfig, ScenarioConfig
from .control_loop import ControllerLike, ControlLoop, GuidanceLike
from .loop_delay import AgedReader, has_age_model, seeded_ages
from .plant import STATE_NAMES
from .records import RecordLog, RowLog
from .sim_rig import SimulatedRig

__all__ = ["SimResult", "simulate", "ControllerLike", "GuidanceLike", "TRUTH_KEYS"]

TRUTH_KEYS = ("F_handle_X", "F_handle_Y", "F_human_0", "F_human_1", "F_env_0", "F_env_1")


@dataclass
class SimResult:
    """Time series of a closed-loop run.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    data : dict of str to ndarray, each shape (N,)
        Plant states (``STATE_NAMES``), true handle force ``F_handle_X/Y`` [N], true human
        and environment generalized forces ``F_human_0/1``, ``F_env_0/1`` [N·m, N], measured
        values ``meas_*``, flow commands ``Q_theta_cmd``, ``Q_x_cmd`` [m³/s], the controller's
        ``ctrl_*`` state, the guidance ``guide_*`` state.
    scenario, rig : the configuration used.

    """

    t: np.ndarray
    data: dict[str, np.ndarray]
    scenario: ScenarioConfig
    rig: RigConfig
    meta: dict[str, float | list[float]] = field(default_factory=dict)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]


def simulate(
    rig: RigConfig,
    scenario: ScenarioConfig,
    loop: LoopParams,
    controller: ControllerLike | None,
    guidance: GuidanceLike | None = None,
    duration: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    command_ages: np.ndarray | None = None,
) -> SimResult:
    """Run one scenario in closed loop.

    Parameters
    ----------
    rig : RigConfig
        The simulated plant (the "true" physics).
    scenario : ScenarioConfig
        The simulated world: operator, environment, initial state, substeps, seed, delay.
    loop : LoopParams
        Rate and duration of the run (``loop.*``).
    controller : ControllerLike or None
        None commands zero flow (open loop).
    guidance : GuidanceLike or None
        Optional guidance (PVFC + obstacles).
    duration : float, optional
        Overrides ``loop.duration`` [s].
    progress : callable, optional
        Called as ``progress(k, n)`` every 1000 samples.
    command_ages : ndarray of int, optional
        Extra command age per sample [samples] on top of ``sensor_delay``
        (:mod:`hpa_core.loop_delay`; default: the seeded sequence of ``scenario.sim.delay_*``
        when any is set, else none).

    Returns
    -------
    SimResult

    """
    sim = scenario.sim
    dt = loop.dt
    T = loop.duration if duration is None else duration
    n = int(round(T / dt))
    plant = SimulatedRig(rig, scenario, loop)
    control = ControlLoop(controller, guidance)
    plant.open()
    plant.enable()
    read = plant.read
    if command_ages is None and has_age_model(sim):
        command_ages = seeded_ages(n, sim)
    if command_ages is not None:  # the loop delay as real time sees it
        read = AgedReader(plant.read, command_ages).read
    extra_keys = (*TRUTH_KEYS, "meas_theta", "meas_x", "meas_theta_dot", "meas_x_dot", "meas_P_theta",
                  "meas_P_rod", "meas_P_m1", "meas_P_m2", "meas_F_X", "meas_F_Y",
                  "Q_theta_cmd", "Q_x_cmd", "F_guide_0", "F_guide_1")
    # one tuple per sample, turned into columns chunk by chunk (records.RowLog)
    rows = RowLog((*STATE_NAMES, *extra_keys))
    ctrl_log, guide_log = RecordLog(), RecordLog()
    ts = np.arange(n) * dt
    for k in range(n):
        meas = read()
        step = control.step(meas)
        plant.write(*step.Q)
        if step.guidance is not None:
            guide_log.append(step.guidance)
        if step.control is not None:
            ctrl_log.append(step.control)
        # record the true state and forces at t_k
        gt = plant.truth()
        Qc, F_guide = step.Q, step.F_guide
        rows.append((*plant.state, *map(gt.__getitem__, TRUTH_KEYS), *meas.q, *meas.qd,
                     *meas.pressures, *meas.F_handle, Qc[0], Qc[1], *F_guide))
        plant.advance()
        if progress is not None and k % 1000 == 0:
            progress(k, n)
    plant.close()
    data = rows.columns()
    if not data:  # no samples: empty columns
        data = {key: np.asarray([]) for key in rows.keys}
    data.update(ctrl_log.columns("ctrl_"))
    data.update(guide_log.columns("guide_"))
    return SimResult(ts, data, scenario, rig, {"dt": dt, "final_state": list(plant.state)})
