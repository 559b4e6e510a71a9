"""The template's side of the port: every sample checked, every write clamped.

:class:`GuardedPort` wraps the adapter and is what the driver node (and, in-process, the
controller through :class:`hpa_core.port_loop.PortLoop`) uses as the hardware port, so that
no path reaches the adapter around the checks:

* :meth:`GuardedPort.read`: the adapter's sample is checked for finiteness and against the
  physical ranges of the rig (:class:`hpa_core.hardware.InputLimits`: the hard stops widened
  by ``sensors.travel_margin_*``, ``sensors.speed_margin`` × the device-limited speeds, the
  gauge pressures [p_floor, P_relief] widened by ``sensors.pressure_margin``, the force
  sensor's ``sensors.force_range``). A sample outside them raises :class:`InputFaultError` naming
  the quantity and value: it is never published and never reaches a controller; the node
  counts it and goes to the safe state.
* :meth:`GuardedPort.write`: the flows are clamped to the adapter's :attr:`limits`
  (:meth:`hpa_core.hardware.DeviceLimits.clamp`, NaN → 0): the command gate has already
  clamped what came over ROS, the in-process controller's output is clamped here, and the
  adapter never sees a flow beyond its limits.

It also answers for the adapter's optional members and capabilities (``wait``,
``truth_row``, ``counters``, ``done``; ``PACED_BY_WRITES``, ``marker_pose``, ``rebuild``,
``status``, ``rig_fault``: :class:`hpa_core.hardware.Adapter`), with the template's defaults when the
adapter has none; :meth:`GuardedPort.rebuild` also moves the input ranges to the new rig.
"""

from __future__ import annotations

from math import isfinite
from typing import Any

from hpa_core.config import RigConfig, ScenarioConfig
from hpa_core.hardware import DeviceLimits, InputLimits, has_own
from hpa_core.sensors import Measurement

__all__ = ["GuardedPort", "InputFaultError"]


class InputFaultError(Exception):
    """A sample outside the physical ranges (or not finite); the message names the value."""


class GuardedPort:
    """The adapter behind the template's checks (see the module docstring).

    Parameters
    ----------
    adapter : HardwarePort
        The lab's (or the simulated / UDP) adapter.
    inputs : InputLimits
        Accepted ranges of a sample.

    Attributes
    ----------
    samples_read, samples_rejected, writes_clamped : int
        Counters for ``/diagnostics``.
    last_problem : str
        The last rejected sample's first bad value (``"pitch position 3.1 rad"``).

    """

    def __init__(self, adapter: Any, inputs: InputLimits):
        self.adapter = adapter
        self.inputs = inputs
        self.samples_read = 0
        self.samples_rejected = 0
        self.writes_clamped = 0
        self.last_problem = ""
        self._wait = getattr(adapter, "wait", None)
        # the template's default truth_row (None: real hardware) is no ground truth
        self._truth = adapter.truth_row if has_own(type(adapter), "truth_row") else None

    # ------------------------------------------------------------------ the port -------
    @property
    def limits(self) -> DeviceLimits:
        """The adapter's device limits."""
        return self.adapter.limits

    @property
    def enabled(self) -> bool:
        """Whether the adapter applies writes."""
        return self.adapter.enabled

    def open(self) -> None:
        """Open the adapter."""
        self.adapter.open()

    def close(self) -> None:
        """Close the adapter (zero flow)."""
        self.adapter.close()

    def enable(self) -> None:
        """Enable the adapter."""
        self.adapter.enable()

    def disable(self) -> None:
        """Disable the adapter (zero flow, held)."""
        self.adapter.disable()

    def read(self) -> Measurement:
        """The adapter's newest sample, checked.

        Raises
        ------
        InputFaultError
            A value is not finite or outside its physical range.

        """
        m = self.adapter.read()
        self.samples_read += 1
        problem = self.problem(m)
        if problem is not None:
            self.samples_rejected += 1
            self.last_problem = problem
            raise InputFaultError(problem)
        return m

    def problem(self, m: Measurement) -> str | None:
        """The first impossible value of sample ``m`` (``"<quantity> <value>"``), or None."""
        values = (m.t, *m.q, *m.qd, *m.pressures, *m.F_handle)
        if len(m.q) != 2 or len(m.qd) != 2 or len(m.pressures) != 4 or len(m.F_handle) != 2:
            return "sample shape (q, qd: 2, pressures: 4, F_handle: 2 values)"
        if not all(isfinite(v) for v in values):
            return "non-finite value in " + ", ".join(
                f"{n}={v!r}" for n, v in zip(("t", "theta", "x", "theta_dot", "x_dot", "P_0",
                                              "P_1", "P_2", "P_3", "F_X", "F_Y"), values,
                                             strict=True) if not isfinite(v))
        return self.inputs.measurement_problem(m.q, m.qd, m.pressures, m.F_handle)

    def write(self, Q_theta: float, Q_x: float) -> None:
        """Clamp to the limits (NaN → 0) and write."""
        Q = self.adapter.limits.clamp(Q_theta, Q_x)
        if Q != (Q_theta, Q_x):
            self.writes_clamped += 1
        self.adapter.write(Q[0], Q[1])

    # ------------------------------------------------------------------ optional -------
    @property
    def has_wait(self) -> bool:
        """Whether the adapter tells when a new sample is there."""
        return self._wait is not None

    def wait(self, timeout: float) -> bool:
        """The adapter's ``wait`` (True at once without one)."""
        return True if self._wait is None else bool(self._wait(timeout))

    def truth_row(self) -> tuple[tuple[str, ...], tuple[float, ...]] | None:
        """The adapter's ground truth of the sample last read, or None."""
        return None if self._truth is None else self._truth()

    @property
    def has_truth(self) -> bool:
        """Whether the adapter has a ``truth_row`` of its own (not the template's None)."""
        return self._truth is not None

    @property
    def counters(self) -> dict[str, int]:
        """The adapter's own counters (empty without)."""
        return dict(getattr(self.adapter, "counters", None) or {})

    @property
    def done(self) -> bool:
        """Whether the adapter says its rig ended its run (False without ``done``)."""
        return bool(getattr(self.adapter, "done", False))

    # ------------------------------------------------------------------ capabilities ---
    @property
    def paced_by_writes(self) -> bool:
        """Whether the rig's time moves only in ``write`` (a simulated rig)."""
        return bool(getattr(self.adapter, "PACED_BY_WRITES", False))

    @property
    def has_markers(self) -> bool:
        """Whether the adapter sees its true pose (``marker_pose`` of its own)."""
        return has_own(type(self.adapter), "marker_pose")

    def marker_pose(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """True tip position [m] and handle force [N] of the sample last read, or None."""
        method = getattr(self.adapter, "marker_pose", None)
        return method() if callable(method) else None

    def rebuild(self, rig: RigConfig, scenario: ScenarioConfig) -> None:
        """New physics for the adapter; the input ranges follow the new rig."""
        self.adapter.rebuild(rig, scenario)
        self.inputs = InputLimits.from_rig(rig)

    @property
    def status(self) -> list[tuple[str, str]]:
        """The adapter's extra ``/diagnostics`` keys (none without)."""
        return list(getattr(self.adapter, "status", None) or [])

    @property
    def rig_fault(self) -> str | None:
        """The adapter's own fault for ERROR on ``/diagnostics`` (None without)."""
        return getattr(self.adapter, "rig_fault", None)
