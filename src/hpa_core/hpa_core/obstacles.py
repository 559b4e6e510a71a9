"""Obstacle avoidance by an artificial potential field, equations.md §5, eq. (55).

Each obstacle is a disc in tip coordinates (centre c [m], radius r_o [m]). With the clearance
s = |X − c| − r_o [m] (distance of the tip X to the obstacle boundary), its potential is

    U(s) = η f(s/λ) w(s/s_r),   f(z) = 1/(e^z − 1),   w(u) = (1 − u²)² for 0 ≤ u < 1, else 0

η = ``strength`` [J], λ = ``decay`` length [m], s_r = ``range`` of influence [m] (measured
from the boundary). It has every property the paper asks for (section 5.1):

- U ≥ 0, radially symmetric about c, decaying exponentially (e^{−s/λ}) with distance;
- zero beyond the range s_r, and smoothly so: w(1) = w'(1) = 0 makes U C¹ everywhere;
- unbounded at the boundary, U ≈ ηλ/s as s → 0⁺, so no finite energy reaches it.

dU/ds = η [f'(s) w(u) + f(s) w'(u)/s_r] with f = (λ/s)e^{−s/λ}, f' = −f (1/s + 1/λ),
w'(u) = −4u(1 − u²). The tip-space gradient is ∇_X U = (dU/ds) (X − c)/|X − c| and the joint
force (55) is F_OA = −∂U/∂q = −J_tip(q)ᵀ ∇_X U. Several obstacles add. For s below
``min_clearance`` (only if the tip is ever inside) U and its gradient are evaluated at
s = ``min_clearance`` so they stay finite and keep pushing outward.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .arm import Arm, Vec2

__all__ = ["CircularObstacle", "ObstacleField", "obstacles_from_params"]


@dataclass(frozen=True)
class CircularObstacle:
    """One circular prohibited region and its potential.

    Attributes
    ----------
    centre : (float, float)
        Centre in tip coordinates [m].
    radius : float
        r_o [m].
    strength : float
        η [J].
    decay : float
        λ [m].
    range : float
        s_r [m]: U = 0 for clearances s ≥ s_r.

    """

    centre: Vec2
    radius: float
    strength: float
    decay: float
    range: float

    def potential_s(self, s: float) -> tuple[float, float]:
        """U(s) [J] and dU/ds [N] at clearance s > 0 [m] (s ≥ range gives zeros)."""
        sr = self.range
        if s >= sr:
            return 0.0, 0.0
        lam = self.decay
        em1 = math.expm1(s / lam)
        f = 1.0 / em1
        fp = -(em1 + 1.0) / (em1 * em1)
        u = s / sr
        one = 1.0 - u * u
        w = one * one
        wp = -4.0 * u * one
        eta = self.strength
        return eta * f * w, eta * (fp * w / lam + f * wp / sr)

    def clearance_f(self, X: float, Y: float) -> float:
        """Clearance s = |X − c| − r_o [m] (negative inside)."""
        return math.hypot(X - self.centre[0], Y - self.centre[1]) - self.radius


class ObstacleField:
    """Sum of the potentials of any number of circular obstacles, and its force (55).

    Parameters
    ----------
    obstacles : iterable of CircularObstacle
        The prohibited regions.
    min_clearance : float
        Clearance below which U is continued linearly (C¹, finite) [m].

    """

    def __init__(self, obstacles: Iterable[CircularObstacle], min_clearance: float = 1e-4):
        self.obstacles = tuple(obstacles)
        self.min_clearance = float(min_clearance)

    def tip_potential_f(self, X: float, Y: float) -> tuple[float, Vec2, float]:
        """U_oa [J], ∇_X U_oa [N] and the smallest clearance [m] at tip point (X, Y).

        The clearance is ``inf`` without obstacles.
        """
        U = gx = gy = 0.0
        smin = math.inf
        for ob in self.obstacles:
            ex, ey = X - ob.centre[0], Y - ob.centre[1]
            d = math.hypot(ex, ey)
            s = d - ob.radius
            smin = min(smin, s)
            if s >= ob.range:
                continue
            sm = self.min_clearance
            if s >= sm:
                u, du = ob.potential_s(s)
            else:
                u, du = ob.potential_s(sm)
                u += du * (s - sm)
            U += u
            if d > 0.0:
                gx += du * ex / d
                gy += du * ey / d
        return U, (gx, gy), smin

    def potential_f(self, theta: float, x: float) -> tuple[float, Vec2, float]:
        """U_oa(q) [J], F_OA = −J_tipᵀ ∇_X U [N·m, N] (55) and the smallest clearance [m]."""
        X, Y = Arm.tip_f(theta, x)
        U, (gx, gy), smin = self.tip_potential_f(X, Y)
        a, b, c, d = Arm.J_tip_f(theta, x)
        return U, (-(a * gx + c * gy), -(b * gx + d * gy)), smin

    # --- numpy API ------------------------------------------------------------------------------
    def U(self, q: np.ndarray) -> float:
        """U_oa(q) [J]."""
        return self.potential_f(float(q[0]), float(q[1]))[0]

    def F_OA(self, q: np.ndarray) -> np.ndarray:
        """F_OA(q) = −∂U_oa/∂q, shape (2,) [N·m, N]."""
        return np.array(self.potential_f(float(q[0]), float(q[1]))[1])

    def clearance(self, p: np.ndarray) -> float:
        """Smallest clearance of the tip point p = (X, Y) [m]."""
        return self.tip_potential_f(float(p[0]), float(p[1]))[2]


def obstacles_from_params(p) -> ObstacleField:  # p: GuidanceParams
    """The obstacles of ``guidance.obstacles`` (rows X, Y, radius, strength, decay, range).

    Parameters
    ----------
    p : GuidanceParams
        Validated guidance parameters.

    Returns
    -------
    ObstacleField

    """
    obs = [CircularObstacle((r[0], r[1]), r[2], r[3], r[4], r[5]) for r in p.obstacle_rows()]
    return ObstacleField(obs, p.min_clearance)
