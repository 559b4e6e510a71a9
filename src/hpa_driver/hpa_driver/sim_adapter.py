"""``driver.adapter: sim``: the simulated rig behind the adapter interface, in this process.

:class:`SimAdapter` wraps :class:`hpa_core.sim_rig.SimulatedRig`, the same sampled plant
object ``simulate()`` and ``hpa-plant`` drive, so a lock-step run of the driver template with
it is bit-identical to ``simulate()`` (``tests/driver/test_lockstep.py``). It is also the
worked example of an adapter: the whole class is the contract of
:class:`hpa_driver.adapter.Adapter`.

The simulated rig is its own clock: :meth:`SimAdapter.write` writes the command and then
integrates one control period with it (``SimulatedRig.advance``); time moves only there, as a
real rig's time moves on its own while the command is held. :meth:`SimAdapter.wait` returns
True at once (the next sample is always there) and :meth:`SimAdapter.truth_row` is the rig's
ground-truth row of the sample last read (captured before the rig advances).

It has the simulated rig's capabilities (:class:`hpa_core.hardware.Adapter`), which make the
driver with this adapter the plant node (``hpa-plant`` is that node): it simulates the
operator, the environment and the initial state (``SIMULATES_WORLD``: the node mounts
``scenario.*``), its time moves only in
``write`` (``PACED_BY_WRITES``: ``plant.slow_clock`` may hold it), it sees its true pose
(``marker_pose``: ``/hpa/markers``), it changes its physics at runtime (``rebuild``: the rig
and scenario physics parameters are writable), and it reports its time and whether its state
is finite (``status``).
"""

from __future__ import annotations

import math

from hpa_core.config import RigConfig, ScenarioConfig
from hpa_core.hardware import DeviceLimits
from hpa_core.sensors import Measurement
from hpa_core.sim_rig import SimulatedRig

from .adapter import Adapter, AdapterContext

__all__ = ["SimAdapter"]


class SimAdapter(Adapter):
    """The simulated rig as an adapter (see the module docstring).

    Parameters
    ----------
    context : AdapterContext
        Its rig and scenario are the true physics, operator and environment; its loop the
        sample rate and run length.

    Attributes
    ----------
    rig : SimulatedRig
        The sampled plant.

    """

    SIMULATES_WORLD = True
    PACED_BY_WRITES = True

    def __init__(self, context: AdapterContext) -> None:
        super().__init__(context)
        if context.scenario is None:
            raise ValueError("the simulated rig needs its world: AdapterContext.scenario")
        self.rig = SimulatedRig(context.rig, context.scenario, context.loop)
        self._read_k = -1
        self._row: tuple[tuple[str, ...], tuple[float, ...]] | None = None
        self._pose: tuple[tuple[float, float], tuple[float, float]] | None = None

    @property
    def limits(self) -> DeviceLimits:
        """The simulated devices' limits (``DeviceLimits.from_rig``)."""
        return self.rig.limits

    @property
    def enabled(self) -> bool:
        """Whether written commands are applied."""
        return self.rig.enabled

    def open(self) -> None:
        """Nothing to connect to; flow zero."""
        self.rig.open()

    def close(self) -> None:
        """Zero flow."""
        self.rig.close()

    def enable(self) -> None:
        """Apply the commands written from now on."""
        self.rig.enable()

    def disable(self) -> None:
        """Zero flow now and hold (the rig's applied command is zeroed)."""
        self.rig.disable()

    def read(self) -> Measurement:
        """The (delayed, noisy) sample of the rig's current period, stamped t_k."""
        m = self.rig.read()
        if self.rig.k != self._read_k:
            self._read_k, self._row, self._pose = self.rig.k, None, None
        return m

    def write(self, Q_theta: float, Q_x: float) -> None:
        """Write the flows and integrate one period with them held (the rig's time moves)."""
        rig = self.rig
        if rig.k == self._read_k:  # the sample last read: captured before the rig moves on
            if self._row is None:
                self._row = rig.truth_row()
            if self._pose is None:
                self._pose = self.marker_pose()
        rig.write(Q_theta, Q_x)
        rig.advance()

    def wait(self, timeout: float) -> bool:
        """Whether a sample not read yet is there (no waiting: the rig advances in write).

        True after a write (the rig advanced) and before the first read.
        """
        return self.rig.k != self._read_k

    def truth_row(self) -> tuple[tuple[str, ...], tuple[float, ...]] | None:
        """Ground truth of the sample last read (true state, forces, commands)."""
        if self._row is None and self.rig.k == self._read_k:
            self._row = self.rig.truth_row()
        return self._row

    @property
    def counters(self) -> dict[str, int]:
        """Writes the rig clamped again, writes while disabled (not applied)."""
        return {"writes clamped by the rig": self.rig.clamped_writes,
                "writes while disabled": self.rig.ignored_writes}

    # ------------------------------------------------------------------ capabilities ---
    def marker_pose(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """True tip position [m] and exact handle force [N] of the sample last read.

        Captured before a write moves the rig on (the in-process loop publishes after it).
        """
        if self._pose is not None and self.rig.k != self._read_k:
            return self._pose
        return self.rig.tip(), self.rig.exact().F_handle

    def rebuild(self, rig: RigConfig, scenario: ScenarioConfig) -> None:
        """New physics (rig values, operator, environment) from the next substep; state kept."""
        self.rig.rebuild(rig, scenario)

    @property
    def status(self) -> list[tuple[str, str]]:
        """Simulated time and whether the true state is finite."""
        return [("sim time [s]", f"{self.rig.t:.4f}"),
                ("state finite", str(self.rig_fault is None).lower())]

    @property
    def rig_fault(self) -> str | None:
        """``non-finite plant state`` when the simulation diverged, else None."""
        return None if all(math.isfinite(v) for v in self.rig.state) else "non-finite plant state"
