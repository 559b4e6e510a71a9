"""ROS-free closed-loop simulator: plant + operator + environment + controller (+ guidance).

The loop runs at the control rate dt = 1/control_rate. At sample k (t_k = k dt):

1. the sensors sample the plant (noise, quantization), the sample enters a FIFO that delays
   it by ``sim.sensor_delay`` samples;
2. ``F_guide = guidance.step(measurement, V_L)`` when a guidance object is given (V_L from
   the controller's previous output, q̇ before the first);
3. ``out = controller.step(measurement, F_guide)``; ``out.Q_theta``, ``out.Q_x`` are held
   constant while the plant integrates ``sim.substeps`` RK4 substeps to t_{k+1}.

Controller interface (duck-typed): ``step(Measurement, F_guide) -> object`` with float
attributes ``Q_theta``, ``Q_x``, and optionally ``flat() -> dict[str, float]`` for logging.
Guidance interface: ``step(Measurement, V_L) -> object`` with ``F_guide`` (2 floats) and
optionally ``flat()``.

The result holds numpy arrays of every plant state, input and output at each sample.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .config import RigConfig, ScenarioConfig
from .plant import STATE_NAMES, Plant, PlantModel
from .sensors import Measurement, Sensors

TRUTH_KEYS = ("F_handle_X", "F_handle_Y", "F_human_0", "F_human_1", "F_env_0", "F_env_1")


class ControllerLike(Protocol):
    """What the simulator needs of a controller."""

    def step(self, m: Measurement, F_guide: tuple[float, float]) -> Any:
        """One sample in, an object with Q_theta and Q_x out."""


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
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]


def simulate(
    rig: RigConfig,
    scenario: ScenarioConfig,
    controller: ControllerLike | None,
    guidance: Any | None = None,
    duration: float | None = None,
    progress: Any | None = None,
) -> SimResult:
    """Run one scenario in closed loop.

    Parameters
    ----------
    rig : RigConfig
        The simulated plant (the "true" physics).
    scenario : ScenarioConfig
        Operator, environment, initial state, rate, substeps, seed, delay and duration.
    controller : object or None
        See the module docstring; None commands zero flow (open loop).
    guidance : object or None
        Optional guidance (PVFC + obstacles).
    duration : float, optional
        Overrides ``scenario.sim.duration`` [s].
    progress : callable, optional
        Called as ``progress(k, n)`` every 1000 samples.

    Returns
    -------
    SimResult

    """
    sim = scenario.sim
    dt = 1.0 / sim.control_rate
    T = sim.duration if duration is None else duration
    n = int(round(T / dt))
    model = PlantModel.build(rig, scenario)
    plant = Plant(model, model.initial_state(scenario.initial), dt / sim.substeps)
    sensors = Sensors(rig.sensors, seed=sim.seed)
    fifo: deque[Measurement] = deque()
    rows: dict[str, list[float]] = {k: [] for k in STATE_NAMES}
    extra_keys = (*TRUTH_KEYS, "meas_theta", "meas_x", "meas_theta_dot", "meas_x_dot", "meas_P_theta",
                  "meas_P_rod", "meas_P_m1", "meas_P_m2", "meas_F_X", "meas_F_Y",
                  "Q_theta_cmd", "Q_x_cmd", "F_guide_0", "F_guide_1")
    for k in extra_keys:
        rows[k] = []
    ctrl_rows: dict[str, list[float]] = {}
    guide_rows: dict[str, list[float]] = {}
    ts = np.arange(n) * dt
    V_L: tuple[float, float] | None = None
    for k in range(n):
        t = k * dt
        plant.t = t  # exact sample time, no accumulated round-off
        y = plant.y
        exact = model.exact_measurement(t, y)
        fifo.append(sensors.measure(exact))
        meas = fifo.popleft() if len(fifo) > sim.sensor_delay else fifo[0]
        F_guide = (0.0, 0.0)
        if guidance is not None:
            g = guidance.step(meas, V_L if V_L is not None else meas.qd)
            F_guide = tuple(g.F_guide)
            _log(guide_rows, g, "guide_")
        if controller is not None:
            out = controller.step(meas, F_guide)
            Qc = (out.Q_theta, out.Q_x)
            V_L = getattr(out, "V_L", None)
            _log(ctrl_rows, out, "ctrl_")
        else:
            Qc = (0.0, 0.0)
        # record the true state and forces at t_k
        for name, v in zip(STATE_NAMES, y, strict=True):
            rows[name].append(v)
        gt = model.ground_truth(t, y)
        vals = (*(gt[key] for key in TRUTH_KEYS),
                *meas.q, *meas.qd, *meas.pressures, *meas.F_handle, Qc[0], Qc[1], *F_guide)
        for key, v in zip(extra_keys, vals, strict=True):
            rows[key].append(v)
        plant.advance(Qc[0], Qc[1], sim.substeps)
        if progress is not None and k % 1000 == 0:
            progress(k, n)
    data = {k: np.asarray(v) for k, v in rows.items()}
    data.update({k: np.asarray(v) for k, v in ctrl_rows.items()})
    data.update({k: np.asarray(v) for k, v in guide_rows.items()})
    return SimResult(ts, data, scenario, rig, {"dt": dt, "final_state": list(plant.y)})


def _log(rows: dict[str, list[float]], obj: Any, prefix: str) -> None:
    flat = getattr(obj, "flat", None)
    if flat is None:
        return
    for key, v in flat().items():
        rows.setdefault(prefix + key, []).append(v)
