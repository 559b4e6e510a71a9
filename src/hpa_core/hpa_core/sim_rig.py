"""The simulated rig: plant + sensors + sensor-delay FIFO + ground truth, one sample at a time.

:class:`SimulatedRig` implements :class:`hpa_core.hardware.HardwarePort` for the simulated
machine and is the only place where a sample is taken, delayed and turned into the actuator
force F_a. Both :func:`hpa_core.simulator.simulate` and the ``hpa-plant`` node drive it, so
the node equals the simulator by construction.

At sample k (t_k = k dt, dt = 1/``loop.rate``):

1. :meth:`read`: the plant time is set to t_k exactly (no accumulated round-off), the sensors
   sample the exact measurement of the state (noise, quantization) and the sample enters a
   FIFO that delays it by ``scenario.sim.sensor_delay`` samples (the first one repeated while
   the FIFO fills); the delayed sample is returned, stamped t_k. A second read at the same k
   returns the same sample (the noise generator is drawn once per sample).
2. :meth:`write`: the flow commands held over [t_k, t_k+1] (zero while disabled), clamped to
   the rig's device limits (:meth:`hpa_core.hardware.DeviceLimits.clamp`, NaN → 0): the
   written value is :attr:`written`, the applied one :attr:`command`.
3. :meth:`advance`: ``scenario.sim.substeps`` RK4 substeps with the command held; k += 1.
   The simulated rig is its own clock, so time moves only here (a real rig has no advance).
"""

from __future__ import annotations

from collections import deque

from .arm import Vec2
from .config import LoopParams, RigConfig, ScenarioConfig
from .hardware import DeviceLimits
from .plant import STATE_NAMES, Plant, PlantModel
from .sensors import Measurement, Sensors

__all__ = ["SimulatedRig", "APPLIED_NAMES", "truth_names"]

#: ground-truth labels of the flow command written to the rig and applied by it [m^3/s]
APPLIED_NAMES = ("Q_theta_written", "Q_x_written", "Q_theta_applied", "Q_x_applied")


class SimulatedRig:
    """One sampled simulated plant (see the module docstring).

    Parameters
    ----------
    rig : RigConfig
        The true physics.
    scenario : ScenarioConfig
        Operator, environment, initial state, substeps, seed and sensor delay.
    loop : LoopParams
        The sample rate and run length (``loop.*``).

    Attributes
    ----------
    k : int
        Index of the sample the state is at (t = k dt).
    n : int
        Samples in ``loop.duration``.
    dt : float
        Control period [s].
    command : tuple of 2 floats
        Flow commands applied over the next period [m³/s] (clamped to :attr:`limits`).
    written : tuple of 2 floats
        The last flow commands written, before the clamp [m³/s].
    clamped_writes : int
        Writes whose value the clamp changed.
    ignored_writes : int
        Commands written while disabled (not applied).

    """

    def __init__(self, rig: RigConfig, scenario: ScenarioConfig, loop: LoopParams):
        sim = scenario.sim
        self.dt = loop.dt
        self.substeps = sim.substeps
        self.delay = sim.sensor_delay
        self.n = loop.samples
        self.model = PlantModel.build(rig, scenario)
        self.plant = Plant(self.model, self.model.initial_state(scenario.initial),
                           self.dt / sim.substeps)
        self.sensors = Sensors(rig.sensors, seed=sim.seed)
        self._limits = DeviceLimits.from_rig(rig)
        self._fifo: deque[Measurement] = deque()
        self._read: tuple[int, Measurement] | None = None
        self.k = 0
        self.command: Vec2 = (0.0, 0.0)
        self.written: Vec2 = (0.0, 0.0)
        self.ignored_writes = 0
        self.clamped_writes = 0
        self._enabled = False
        self._open = False

    # ------------------------------------------------------------------ the port -------
    @property
    def limits(self) -> DeviceLimits:
        """Device limits of the simulated rig."""
        return self._limits

    @property
    def enabled(self) -> bool:
        """Whether written commands are applied."""
        return self._enabled

    def open(self) -> None:
        """Nothing to connect to; the flow command is zero."""
        self._open = True
        self.command = (0.0, 0.0)

    def close(self) -> None:
        """Zero flow."""
        self.disable()
        self._open = False

    def enable(self) -> None:
        """Apply the commands written from now on."""
        self._enabled = True

    def disable(self) -> None:
        """Zero flow and hold."""
        self._enabled = False
        self.command = (0.0, 0.0)

    def read(self) -> Measurement:
        """The delayed sensor sample of sample k, stamped t_k = k dt [s]."""
        if self._read is not None and self._read[0] == self.k:
            return self._read[1]
        t = self.k * self.dt
        self.plant.t = t  # exact sample time, no accumulated round-off
        self._fifo.append(self.sensors.measure(self.model.exact_measurement(t, self.plant.y)))
        meas = self._fifo.popleft() if len(self._fifo) > self.delay else self._fifo[0]
        if meas.t != t:  # delivered at t_k: stamped t_k, values of t_(k-d)
            meas = Measurement(t, meas.q, meas.qd, meas.pressures, meas.F_handle)
        self._read = (self.k, meas)
        return meas

    def write(self, Q_theta: float, Q_x: float) -> None:
        """Flow commands [m³/s] held over the next period, clamped to the device limits.

        Ignored (counted) while disabled.
        """
        self.written = (float(Q_theta), float(Q_x))
        if not self._enabled:
            self.ignored_writes += 1
            return
        Q = self._limits.clamp(self.written[0], self.written[1])
        if Q != self.written:
            self.clamped_writes += 1
        self.command = Q

    # ------------------------------------------------------------------ simulation -----
    def advance(self) -> None:
        """Integrate [t_k, t_k+1] with :attr:`command` held; k += 1."""
        Q = self.command
        self.plant.advance(Q[0], Q[1], self.substeps)
        self.k += 1

    @property
    def t(self) -> float:
        """Time of sample k [s]."""
        return self.k * self.dt

    @property
    def state(self) -> list[float]:
        """The true plant state at t_k (``hpa_core.plant.STATE_NAMES``)."""
        return self.plant.y

    @property
    def done(self) -> bool:
        """Whether ``loop.duration`` has been simulated."""
        return self.k >= self.n

    def truth(self) -> dict[str, float]:
        """True forces at t_k no sensor sees (:meth:`PlantModel.ground_truth`)."""
        return self.model.ground_truth(self.k * self.dt, self.plant.y)

    def truth_row(self) -> tuple[tuple[str, ...], tuple[float, ...]]:
        """The ground-truth row at t_k: names and values (:func:`truth_names` order).

        The true state (``hpa_core.plant.STATE_NAMES``), the true forces (:meth:`truth`) and
        the flow command written and applied over the period that ended at t_k [m³/s].
        """
        truth = self.truth()
        return ((*STATE_NAMES, *truth, *APPLIED_NAMES),
                (*self.plant.y, *truth.values(), *self.written, *self.command))

    def actuator_force(self, m: Measurement) -> Vec2:
        """Actuator generalized force F_a [N·m, N] from the measured pressures of ``m``."""
        P = m.pressures
        F = self.model.actuators.force_f(m.q[0], P[0], P[2], P[3])
        return (F[0], F[1])

    def tip(self) -> Vec2:
        """True tip position (X, Y) [m] at t_k."""
        y = self.plant.y
        X, Y = self.model.arm.tip_f(y[0], y[1])
        return (X, Y)

    def exact(self) -> Measurement:
        """The noise-free, undelayed measurement of the state at t_k."""
        return self.model.exact_measurement(self.k * self.dt, self.plant.y)

    def rebuild(self, rig: RigConfig, scenario: ScenarioConfig) -> None:
        """New physics (operator, environment, rig values) from the next substep; state kept."""
        model = PlantModel.build(rig, scenario)
        self.model = model
        self.plant.set_model(model)
        self.sensors.params = rig.sensors
        self._limits = DeviceLimits.from_rig(rig)


def truth_names() -> tuple[str, ...]:
    """Labels of :meth:`SimulatedRig.truth_row` (fixed: state, true forces, commands)."""
    return (*STATE_NAMES, "F_handle_X", "F_handle_Y", "F_human_0", "F_human_1", "F_env_0",
            "F_env_1", *APPLIED_NAMES)
