"""One sample of the control loop: guidance, then controller, in :func:`simulate`'s order.

:class:`ControlLoop` is the one place that decides what the guidance and the controller get:

1. ``F_guide = guidance.step(m, V_L)`` with V_L the locked velocity (16) of THIS sample: the
   controller's ``locked_velocity(m)`` (the measured q̇ and its current q̇_v, exactly what its
   step computes next), or the measured q̇ for a controller without one (baseline) or none;
2. ``out = controller.step(m, F_guide)``; its ``Q_theta``, ``Q_x`` are the flow commands
   (zero without a controller). Its ``V_L`` equals the one guidance used, so the PVFC port
   q̄̇ᵀ τ̄ = V_Lᵀ F_PVFC + q̇_F τ_F is zero to round-off on every sample (tested).

Where guidance and controller run in separate processes (the guidance node), the controller's
output arrives one sample late through ``controller_state``; it carries ``qd_v_next``, the
virtual velocity the controller starts the next sample from, and :meth:`ControlLoop.guide`
forms this sample's V_L from it and the measured (q, q̇) with the guidance's arm model and M_v
(:func:`hpa_core.controller.locked_velocity_f`): the same V_L as in-process, bit for bit when
the controller's model of the arm is the rig's (no ``controller.model_error``).

Used by :func:`hpa_core.simulator.simulate` (:meth:`ControlLoop.step`), the controller node
(:meth:`ControlLoop.control`, F_guide from the guidance node), the guidance node
(:meth:`ControlLoop.guide`, V_L handed over from the controller's ``controller_state`` with
:meth:`ControlLoop.hand_over`) and the bag replay (``hpa-replay-check --mode core``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from .arm import Vec2
from .controller import ControllerOutput
from .guidance import GuidanceOutput
from .records import fast_init
from .sensors import Measurement

__all__ = ["ControllerLike", "GuidanceLike", "ControlLoop", "LoopStep"]


class ControllerLike(Protocol):
    """What the loop needs of a controller (``VirtualCoordinationController``, baseline)."""

    def step(self, m: Measurement, F_guide: Vec2 = (0.0, 0.0)) -> ControllerOutput:
        """One sample in, the flow commands and the controller's state out."""
        ...

    def reset(self) -> None:
        """Start afresh from the next sample."""


class GuidanceLike(Protocol):
    """What the loop needs of a guidance (``hpa_core.guidance.Guidance``)."""

    def step(self, m: Measurement, V_L: Vec2) -> GuidanceOutput:
        """One sample and the locked velocity V_L in, F_guide out."""
        ...

    def reset(self) -> None:
        """Forget the flywheel state."""


@fast_init
@dataclass(frozen=True)
class LoopStep:
    """What one sample of the loop produced.

    Attributes
    ----------
    Q : tuple of 2 floats
        Flow commands (Q_θ, Q_x) [m³/s]; zero without a controller.
    F_guide : tuple of 2 floats
        Guidance generalized force [N·m, N]; zero without guidance.
    control : ControllerOutput or None
    guidance : GuidanceOutput or None

    """

    Q: Vec2
    F_guide: Vec2
    control: ControllerOutput | None
    guidance: GuidanceOutput | None


ZERO: Vec2 = (0.0, 0.0)


class ControlLoop:
    """Guidance then controller for one sample (see the module docstring).

    Parameters
    ----------
    controller : ControllerLike or None
        None commands zero flow (open loop, ``controller.kind: none``).
    guidance : GuidanceLike or None
        None: F_guide = 0.

    Attributes
    ----------
    V_L : tuple of 2 floats or None
        Locked velocity of the controller's latest output, for the next guidance step.

    """

    def __init__(self, controller: ControllerLike | None, guidance: GuidanceLike | None = None):
        self.controller = controller
        self.guidance = guidance
        self.V_L: Vec2 | None = None
        self.qd_v_next: Vec2 | None = None

    def hand_over(self, V_L: Vec2 | None, qd_v_next: Vec2 | None = None) -> None:
        """Set what the next guidance step uses (None: the measured q̇).

        The controller's last V_L and, when known, the virtual velocity q̇_v it starts the
        next sample from.
        """
        self.V_L = V_L
        self.qd_v_next = qd_v_next

    def guide(self, m: Measurement) -> GuidanceOutput | None:
        """Guidance step on the handed-over state; None without guidance.

        V_L of this sample from ``qd_v_next`` when it was handed over (finite), else the
        handed-over V_L, else from the measured q̇ through (16) with q̇_v = q̇ (what the
        controller's first sample computes, to the bit; mathematically q̇ itself).
        """
        if self.guidance is None:
            return None
        q = self.qd_v_next
        if self.V_L is None and q is None:
            q = m.qd  # the first sample: q̇_v starts at q̇, as in the controller's own V_L
        if q is not None and math.isfinite(q[0]) and math.isfinite(q[1]) and hasattr(
                self.guidance, "arm"):
            from .controller import locked_velocity_f

            g = self.guidance
            return g.step(m, locked_velocity_f(g.arm, g.M_v, m, q))  # type: ignore[attr-defined]
        return self.guidance.step(m, self.V_L if self.V_L is not None else m.qd)

    def control(self, m: Measurement, F_guide: Vec2 = ZERO) -> ControllerOutput | None:
        """Controller step; its V_L and next q̇_v are handed over to the next guidance step."""
        if self.controller is None:
            return None
        out = self.controller.step(m, F_guide)
        self.V_L = out.V_L
        self.qd_v_next = out.qd_v_next
        return out

    def current_V_L(self, m: Measurement) -> Vec2:
        """V_L (16) of sample ``m`` as the controller will compute it (q̇ without one)."""
        lv = getattr(self.controller, "locked_velocity", None)
        return m.qd if lv is None else lv(m)

    def step(self, m: Measurement) -> LoopStep:
        """One whole sample: guidance on this sample's V_L, then :meth:`control` with F_guide."""
        g = None if self.guidance is None else self.guidance.step(m, self.current_V_L(m))
        F_guide: Vec2 = ZERO if g is None else (g.F_guide[0], g.F_guide[1])
        out = self.control(m, F_guide)
        Q: Vec2 = ZERO if out is None else (out.Q_theta, out.Q_x)
        return LoopStep(Q, F_guide, out, g)

    def reset(self) -> None:
        """Restart the controller and the guidance from the next sample; forget V_L."""
        if self.controller is not None:
            self.controller.reset()
        if self.guidance is not None:
            self.guidance.reset()
        self.V_L = None

    @staticmethod
    def flows(out: ControllerOutput | None) -> Vec2:
        """The flow commands of a controller output (zero for None)."""
        return ZERO if out is None else (out.Q_theta, out.Q_x)
