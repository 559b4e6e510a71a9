"""Environment forces F_env on the arm (unmeasured by the controller), eq. (1).

- payload: a rigid body held at the tip. It is not a force here: the plant carries it in its
  M_p, C_p, G_p (:class:`hpa_core.arm.Arm` with ``payload_mass``, ``payload_inertia``), and
  :meth:`hpa_core.plant.PlantModel.ground_truth` reports its reaction
  −(M_pay q̈ + C_pay q̇ + G_pay) on the machine as part of F_env;
- wall: a plane through ``wall_point`` with inward normal n (pointing into free space);
  penetration δ = −(X_tip − X_w)·n > 0 gives a unilateral spring-damper that only pushes:
  F = n · max(0, k δ − b Ẋ_tip·n);
- external: a scripted profile (tip or joint frame).

Tip-frame forces map to generalized forces by J_tipᵀ.
"""

from __future__ import annotations

from dataclasses import dataclass

from .config import EnvironmentParams
from .profiles import Profile


@dataclass(frozen=True)
class Environment:
    """Environment model."""

    params: EnvironmentParams
    external: Profile
    g: float

    @classmethod
    def from_params(cls, p: EnvironmentParams, g: float) -> Environment:
        """Build from the scenario's environment section."""
        return cls(p, Profile.from_params(p.external), g)

    def wall_penetration(self, tip: tuple[float, float]) -> float:
        """δ [m], positive inside the wall."""
        p = self.params
        if not p.wall_enabled:
            return 0.0
        nx, ny = p.wall_normal
        n = (nx * nx + ny * ny) ** 0.5
        return -((tip[0] - p.wall_point[0]) * nx + (tip[1] - p.wall_point[1]) * ny) / n

    def tip_force(self, t: float, tip: tuple[float, float], tip_d: tuple[float, float]
                  ) -> tuple[float, float]:
        """Environment force in tip coordinates, excluding a joint-frame external profile [N]."""
        p = self.params
        fx, fy = 0.0, 0.0
        if p.wall_enabled:
            d = self.wall_penetration(tip)
            if d > 0.0:
                nx, ny = p.wall_normal
                n = (nx * nx + ny * ny) ** 0.5
                nx, ny = nx / n, ny / n
                vn = tip_d[0] * nx + tip_d[1] * ny
                f = p.wall_stiffness * d - p.wall_damping * vn
                if f > 0.0:
                    fx += f * nx
                    fy += f * ny
        if self.external.frame == "tip":
            ex, ey = self.external(t)
            fx += ex
            fy += ey
        return fx, fy

    def joint_force(self, t: float) -> tuple[float, float]:
        """Joint-frame external profile [N·m, N] (zero when the profile is in the tip frame)."""
        if self.external.frame == "joint":
            return self.external(t)
        return 0.0, 0.0

    def potential(self, tip: tuple[float, float]) -> float:
        """Conservative energy of the environment: the wall spring [J].

        The payload's height and motion are in the plant's arm energy (it is part of M_p, G_p).
        """
        p = self.params
        e = 0.0
        d = self.wall_penetration(tip)
        if d > 0.0:
            e += 0.5 * p.wall_stiffness * d * d
        return e
