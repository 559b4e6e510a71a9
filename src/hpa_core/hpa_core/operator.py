"""Simulated operator: the force a person applies to the handle.

Two models (``operator.model``):

- ``profile``: a scripted force F(t) on the handle (:mod:`hpa_core.profiles`), tip or joint frame.
- ``impedance``: a hand of mass m_h at X_h, held to the handle by a stiff grip (which is also
  the force sensor) and driven by muscles that pull toward an intent::

      F_handle = k_g (X_h − X_tip) + b_g (Ẋ_h − Ẋ_tip)         (force of the hand on the handle)
      m_h Ẍ_h  = F_m − F_handle
      F_m      = sat_Fmax( K (X_i(t) − X_h) + B (Ẋ_i(t) − Ẋ_h) )   for hold / point_to_point / circle
      F_m      = sat_Fmax( F_push · (target − X_h)/|target − X_h| )  for push_toward
      F_m      = sat_Fmax( F_push · Ẋ_tip / max(|Ẋ_tip|, v_0) )    for push_along_velocity

  The person only ever supplies energy in ``push_along_velocity`` (F_m ∥ Ẋ_tip, v_0 = 0.02 m/s).
  X_i(t): hold = the start point; point_to_point = minimum-jerk move to ``target`` over
  ``move_time``; circle = ``circle_centre`` + R (cos, sin)(2π t'/period + φ_0), φ_0 from the
  start point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import OperatorParams
from .profiles import Profile

V0_PUSH = 0.02  # m/s: below this speed push_along_velocity scales its force down linearly


def _sat(fx: float, fy: float, limit: float) -> tuple[float, float]:
    n = math.hypot(fx, fy)
    if n > limit:
        s = limit / n
        return fx * s, fy * s
    return fx, fy


@dataclass(frozen=True)
class Operator:
    """Operator model; the hand states (X_h, Y_h, Ẋ_h, Ẏ_h) are integrated by the plant."""

    params: OperatorParams
    profile: Profile
    start_tip: tuple[float, float]

    @classmethod
    def from_params(cls, p: OperatorParams, start_tip: tuple[float, float]) -> Operator:
        """Build for a run starting with the tip at ``start_tip`` [m]."""
        return cls(p, Profile.from_params(p.profile), (float(start_tip[0]), float(start_tip[1])))

    @property
    def has_hand(self) -> bool:
        """True when the hand states are integrated (impedance model)."""
        return self.params.model == "impedance"

    def intent(self, t: float) -> tuple[float, float, float, float]:
        """Intended hand position and velocity (X_i, Y_i, Ẋ_i, Ẏ_i) [m, m/s]."""
        p = self.params
        X0, Y0 = self.start_tip
        tt = t - p.start_time
        if p.intent == "point_to_point" and tt > 0.0:
            s = min(tt / p.move_time, 1.0)
            sh = 10 * s**3 - 15 * s**4 + 6 * s**5
            sd = (30 * s**2 - 60 * s**3 + 30 * s**4) / p.move_time if s < 1.0 else 0.0
            dX, dY = p.target[0] - X0, p.target[1] - Y0
            return X0 + sh * dX, Y0 + sh * dY, sd * dX, sd * dY
        if p.intent == "circle" and tt > 0.0:
            cx, cy = p.circle_centre
            w = 2 * math.pi / p.circle_period
            ph = math.atan2(Y0 - cy, X0 - cx) + w * tt
            R = p.circle_radius
            return cx + R * math.cos(ph), cy + R * math.sin(ph), -R * w * math.sin(ph), R * w * math.cos(ph)
        return X0, Y0, 0.0, 0.0

    def muscle_force(self, t: float, hand: tuple[float, float, float, float],
                     tip_d: tuple[float, float]) -> tuple[float, float]:
        """Muscle force F_m [N] on the hand."""
        p = self.params
        Xh, Yh, Xhd, Yhd = hand
        if t < p.start_time and p.intent in ("push_toward", "push_along_velocity"):
            return 0.0, 0.0
        if p.intent == "push_toward":
            dx, dy = p.target[0] - Xh, p.target[1] - Yh
            n = math.hypot(dx, dy)
            if n < 1e-9:
                return 0.0, 0.0
            return _sat(p.push_force * dx / n, p.push_force * dy / n, p.force_limit)
        if p.intent == "push_along_velocity":
            v = math.hypot(tip_d[0], tip_d[1])
            s = p.push_force / max(v, V0_PUSH)
            return _sat(s * tip_d[0], s * tip_d[1], p.force_limit)
        Xi, Yi, Xid, Yid = self.intent(t)
        return _sat(p.stiffness * (Xi - Xh) + p.damping * (Xid - Xhd),
                    p.stiffness * (Yi - Yh) + p.damping * (Yid - Yhd), p.force_limit)

    def grip_force(self, hand: tuple[float, float, float, float], tip: tuple[float, float],
                   tip_d: tuple[float, float]) -> tuple[float, float]:
        """Force of the hand on the handle (what the force sensor measures) [N]."""
        p = self.params
        return (p.grip_stiffness * (hand[0] - tip[0]) + p.grip_damping * (hand[2] - tip_d[0]),
                p.grip_stiffness * (hand[1] - tip[1]) + p.grip_damping * (hand[3] - tip_d[1]))

    def hand_accel(self, t: float, hand: tuple[float, float, float, float],
                   tip_d: tuple[float, float], F_handle: tuple[float, float]) -> tuple[float, float]:
        """Ẍ_h [m/s²]."""
        Fm = self.muscle_force(t, hand, tip_d)
        m = self.params.mass
        return (Fm[0] - F_handle[0]) / m, (Fm[1] - F_handle[1]) / m
