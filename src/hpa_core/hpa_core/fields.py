"""Desired velocity fields V(q) for passive velocity field control (equations.md §4).

Every field is defined in tip coordinates X = (X, Y) [m] as a tip velocity V_tip(X) [m/s]
with its Jacobian A(X) = ∂V_tip/∂X [1/s], and mapped to joint space q = [θ, x] by the inverse
tip Jacobian J(q) = ∂X/∂q of :meth:`hpa_core.arm.Arm.J_tip_f`:

    V(q) = J(q)⁻¹ V_tip(X(q))                                     [rad/s, m/s]
    ∂V/∂q_i = J⁻¹ (A J e_i − (∂J/∂q_i) V)                          (from ∂(J V) = A J)

(J⁻¹ = [[−sin θ / x, cos θ / x], [cos θ, sin θ]] exists for x > 0.) ∂V/∂q feeds the
covariant derivative w̄ of (44).

Fields:

- :class:`CircleField`: the paper's example (Fig. 4): with e = X − c, r = |e|,
  V_tip = v_t u_t − k_r (r − R) u_r, u_r = e/r, u_t = d·[−u_r,Y, u_r,X] (d = ±1 the sense).
  u_r is undefined at the centre; it is regularised as e/√(r² + ε²) (ε = ``core_radius``),
  which changes the field by a relative O(ε²/r²) (1e-4 on the circle for ε = 1 mm). Analytic A.
- :class:`EllipseField`: the same law on an implicit curve ρ(X) = 1 with the normalised elliptic
  radius ρ, unit normal n̂ = ∇ρ/|∇ρ|, first-order distance d = (ρ − 1)/|∇ρ| and tangent
  t̂ = d·rot90(n̂): V_tip = s(ρ) (v_t t̂ − k_r d n̂). For equal semi-axes it is the circle.
  Analytic A.
- :class:`PolylineField`: a closed polyline smoothed by a Gaussian kernel of width σ along its
  arc length; numerical A (central differences, verified in ``tests/core/test_guidance_fields``).

All hot-path methods take and return plain floats (``Vec2`` pairs and row-major ``Mat2``
4-tuples), as :mod:`hpa_core.arm` does.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from .arm import Mat2, Vec2

__all__ = ["VelocityField", "CircleField", "EllipseField", "PolylineField", "field_from_params"]

_ROT = (0.0, -1.0, 1.0, 0.0)  # rot90: [x, y] -> [-y, x]


def _inv_J_f(theta: float, x: float) -> Mat2:
    """Inverse tip Jacobian J(q)⁻¹, row-major (x > 0)."""
    c, s = math.cos(theta), math.sin(theta)
    return (-s / x, c / x, c, s)


class VelocityField(ABC):
    """A desired velocity field given in tip coordinates and evaluated in joint space.

    Subclasses implement :meth:`tip_velocity_f` and, when they can, :meth:`tip_jacobian_f`
    (the default is a central difference with step :attr:`fd_step`).
    """

    #: central-difference step of the default tip Jacobian [m]
    fd_step: float = 1e-6

    # --- tip space ------------------------------------------------------------------------
    @abstractmethod
    def tip_velocity_f(self, X: float, Y: float) -> Vec2:
        """Desired tip velocity V_tip(X, Y) [m/s]."""

    def tip_jacobian_f(self, X: float, Y: float) -> Mat2:
        """A = ∂V_tip/∂(X, Y) [1/s], row-major; central differences by default."""
        h = self.fd_step
        a = self.tip_velocity_f(X + h, Y)
        b = self.tip_velocity_f(X - h, Y)
        c = self.tip_velocity_f(X, Y + h)
        d = self.tip_velocity_f(X, Y - h)
        k = 0.5 / h
        return ((a[0] - b[0]) * k, (c[0] - d[0]) * k, (a[1] - b[1]) * k, (c[1] - d[1]) * k)

    # --- joint space (float hot path) --------------------------------------------------------
    def V_f(self, theta: float, x: float) -> Vec2:
        """V(q) = J⁻¹ V_tip(X(q)) [rad/s, m/s]."""
        c, s = math.cos(theta), math.sin(theta)
        vX, vY = self.tip_velocity_f(x * c, x * s)
        return ((-s * vX + c * vY) / x, c * vX + s * vY)

    def V_jac_f(self, theta: float, x: float) -> tuple[Vec2, Mat2]:
        """V(q) and its Jacobian ∂V/∂q (row-major, [[∂V_θ/∂θ, ∂V_θ/∂x], [∂V_x/∂θ, ∂V_x/∂x]]).

        Uses ∂V/∂q_i = J⁻¹ (A J e_i − (∂J/∂q_i) V) with ∂J/∂θ = [[−x c, −s], [−x s, c]] and
        ∂J/∂x = [[−s, 0], [c, 0]] (c = cos θ, s = sin θ).
        """
        c, s = math.cos(theta), math.sin(theta)
        X, Y = x * c, x * s
        vX, vY = self.tip_velocity_f(X, Y)
        a11, a12, a21, a22 = self.tip_jacobian_f(X, Y)
        Vt = (-s * vX + c * vY) / x
        Vx = c * vX + s * vY
        # J e_θ = (−x s, x c), J e_x = (c, s)
        j1 = (-x * s, x * c)
        j2 = (c, s)
        # A J e_i − (∂J/∂q_i) V
        r1 = (a11 * j1[0] + a12 * j1[1] - (-x * c * Vt - s * Vx),
              a21 * j1[0] + a22 * j1[1] - (-x * s * Vt + c * Vx))
        r2 = (a11 * j2[0] + a12 * j2[1] - (-s * Vt),
              a21 * j2[0] + a22 * j2[1] - (c * Vt))
        # J⁻¹ r
        d1 = ((-s * r1[0] + c * r1[1]) / x, c * r1[0] + s * r1[1])
        d2 = ((-s * r2[0] + c * r2[1]) / x, c * r2[0] + s * r2[1])
        return (Vt, Vx), (d1[0], d2[0], d1[1], d2[1])

    # --- numpy API -----------------------------------------------------------------------------
    def path_points(self, n: int = 200) -> np.ndarray:
        """Points (n, 2) [m] along the closed path the field converges to (tip X, Y).

        Used for drawing (markers, figures) and path-error metrics.
        """
        raise NotImplementedError

    def V(self, q: np.ndarray) -> np.ndarray:
        """V(q), shape (2,) [rad/s, m/s]."""
        return np.array(self.V_f(float(q[0]), float(q[1])))

    def dV_dq(self, q: np.ndarray) -> np.ndarray:
        """∂V/∂q, shape (2, 2) (row i: component V_i, column j: derivative by q_j)."""
        return np.reshape(self.V_jac_f(float(q[0]), float(q[1]))[1], (2, 2))

    def V_tip(self, p: np.ndarray) -> np.ndarray:
        """V_tip at the tip point p = (X, Y), shape (2,) [m/s]."""
        return np.array(self.tip_velocity_f(float(p[0]), float(p[1])))

    def A_tip(self, p: np.ndarray) -> np.ndarray:
        """∂V_tip/∂X at p, shape (2, 2) [1/s]."""
        return np.reshape(self.tip_jacobian_f(float(p[0]), float(p[1])), (2, 2))


class CircleField(VelocityField):
    """The paper's circle field V_tip = v_t u_t − k_r (r − R) u_r (equations.md §4, Fig. 4).

    Parameters
    ----------
    centre : (float, float)
        Circle centre c in tip coordinates [m].
    radius : float
        R [m].
    v_t : float
        Tangential speed [m/s].
    k_r : float
        Radial convergence gain [1/s].
    direction : int
        +1 counter-clockwise in (X, Y), −1 clockwise.
    core_radius : float
        ε [m]: u_r = e/√(r² + ε²) so the field is C¹ through the centre.

    """

    def __init__(self, centre: Vec2, radius: float, v_t: float, k_r: float,
                 direction: int = 1, core_radius: float = 1e-3):
        self.centre = (float(centre[0]), float(centre[1]))
        self.radius = float(radius)
        self.v_t = float(v_t)
        self.k_r = float(k_r)
        self.direction = 1.0 if direction >= 0 else -1.0
        self.eps2 = float(core_radius) ** 2

    def path_points(self, n: int = 200) -> np.ndarray:
        """N points of the circle."""
        s = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        return np.column_stack([self.centre[0] + self.radius * np.cos(s),
                                self.centre[1] + self.radius * np.sin(s)])

    def tip_velocity_f(self, X: float, Y: float) -> Vec2:
        """V_tip = v_t u_t − k_r (r − R) u_r [m/s]."""
        ex, ey = X - self.centre[0], Y - self.centre[1]
        r2 = ex * ex + ey * ey
        r = math.sqrt(r2)
        inv = 1.0 / math.sqrt(r2 + self.eps2)
        ux, uy = ex * inv, ey * inv
        vt, kr = self.v_t * self.direction, self.k_r * (r - self.radius)
        return (-vt * uy - kr * ux, vt * ux - kr * uy)

    def tip_jacobian_f(self, X: float, Y: float) -> Mat2:
        """Analytic A: ∂u/∂e = I/ρ − e eᵀ/ρ³ (ρ = √(r² + ε²)), ∂r/∂e = eᵀ/r."""
        ex, ey = X - self.centre[0], Y - self.centre[1]
        r2 = ex * ex + ey * ey
        r = math.sqrt(r2)
        rho2 = r2 + self.eps2
        inv = 1.0 / math.sqrt(rho2)
        inv3 = inv / rho2
        ux, uy = ex * inv, ey * inv
        # ∂u/∂e
        u11, u12, u22 = inv - ex * ex * inv3, -ex * ey * inv3, inv - ey * ey * inv3
        vt = self.v_t * self.direction
        kd = self.k_r * (r - self.radius)
        gx, gy = (ex / r, ey / r) if r > 0.0 else (0.0, 0.0)
        kr = self.k_r
        # V = vt rot(u) − kd u ;  rot(u) = (−u_y, u_x)
        return (-vt * u12 - kr * ux * gx - kd * u11,
                -vt * u22 - kr * ux * gy - kd * u12,
                vt * u11 - kr * uy * gx - kd * u12,
                vt * u12 - kr * uy * gy - kd * u22)


class EllipseField(VelocityField):
    """Converge to and circulate an ellipse; the circle law on an implicit curve.

    In the ellipse frame z = Rᵀ(X − c) (R the rotation by ``angle``), with D = diag(1/a², 1/b²):
    ρ = √(zᵀ D z), g = ∇ρ = D z/ρ, H = ∇²ρ = (D − g gᵀ)/ρ, n̂ = g/|g|, t̂ = d·rot90(n̂),
    δ = (ρ − 1)/|g| (first-order signed distance to the curve, exact for a circle) and

        V_tip = s(ρ) (v_t t̂ − k_r δ n̂),   s(ρ) = ρ/√(ρ² + ε_ρ²),   ε_ρ = ε/√(a b).

    For a = b = R this is :class:`CircleField` exactly (δ = r − R, s n̂ = e/√(r² + ε²)).
    The Jacobian is analytic: ∂n̂ = (I − n̂n̂ᵀ) H/|g|, ∂δ = n̂ᵀ(I − δ H/|g|), ∂s = s'(ρ) gᵀ.

    Parameters
    ----------
    centre : (float, float)
        Centre [m].
    semi_axes : (float, float)
        a (along the rotated X axis) and b [m].
    angle : float
        Rotation of the a axis [rad].
    v_t, k_r, direction, core_radius
        As :class:`CircleField`.

    """

    def __init__(self, centre: Vec2, semi_axes: Vec2, angle: float, v_t: float, k_r: float,
                 direction: int = 1, core_radius: float = 1e-3):
        self.centre = (float(centre[0]), float(centre[1]))
        a, b = float(semi_axes[0]), float(semi_axes[1])
        self.semi_axes = (a, b)
        self.D = (1.0 / (a * a), 1.0 / (b * b))
        self.cos, self.sin = math.cos(angle), math.sin(angle)
        self.v_t = float(v_t)
        self.k_r = float(k_r)
        self.direction = 1.0 if direction >= 0 else -1.0
        self.eps_rho2 = float(core_radius) ** 2 / (a * b)

    def path_points(self, n: int = 200) -> np.ndarray:
        """N points of the ellipse."""
        s = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        u, v = self.semi_axes[0] * np.cos(s), self.semi_axes[1] * np.sin(s)
        return np.column_stack([self.centre[0] + self.cos * u - self.sin * v,
                                self.centre[1] + self.sin * u + self.cos * v])

    def _local(self, X: float, Y: float) -> tuple[Vec2, Mat2]:
        """Field and Jacobian in the ellipse frame at tip point (X, Y)."""
        ex, ey = X - self.centre[0], Y - self.centre[1]
        c, s = self.cos, self.sin
        zx, zy = c * ex + s * ey, -s * ex + c * ey
        D1, D2 = self.D
        rho2 = D1 * zx * zx + D2 * zy * zy
        if rho2 <= 1e-300:
            return (0.0, 0.0), (0.0, 0.0, 0.0, 0.0)
        rho = math.sqrt(rho2)
        gx, gy = D1 * zx / rho, D2 * zy / rho
        H11, H12, H22 = (D1 - gx * gx) / rho, -gx * gy / rho, (D2 - gy * gy) / rho
        n = math.hypot(gx, gy)
        nx, ny = gx / n, gy / n
        dlt = (rho - 1.0) / n
        d = self.direction
        tx, ty = -d * ny, d * nx
        # ∂n̂ = (I − n̂n̂ᵀ) H / n
        P11, P12, P22 = 1.0 - nx * nx, -nx * ny, 1.0 - ny * ny
        N11 = (P11 * H11 + P12 * H12) / n
        N12 = (P11 * H12 + P12 * H22) / n
        N21 = (P12 * H11 + P22 * H12) / n
        N22 = (P12 * H12 + P22 * H22) / n
        # ∂t̂ = d rot90 ∂n̂
        T11, T12, T21, T22 = -d * N21, -d * N22, d * N11, d * N12
        # ∂δ = n̂ᵀ − δ n̂ᵀ H / n
        dd1 = nx - dlt * (nx * H11 + ny * H12) / n
        dd2 = ny - dlt * (nx * H12 + ny * H22) / n
        vt, kr = self.v_t, self.k_r
        Bx, By = vt * tx - kr * dlt * nx, vt * ty - kr * dlt * ny
        B11 = vt * T11 - kr * (nx * dd1 + dlt * N11)
        B12 = vt * T12 - kr * (nx * dd2 + dlt * N12)
        B21 = vt * T21 - kr * (ny * dd1 + dlt * N21)
        B22 = vt * T22 - kr * (ny * dd2 + dlt * N22)
        e2 = self.eps_rho2
        q = rho2 + e2
        sm = rho / math.sqrt(q)
        sp = e2 / (q * math.sqrt(q))
        return ((sm * Bx, sm * By),
                (sm * B11 + Bx * sp * gx, sm * B12 + Bx * sp * gy,
                 sm * B21 + By * sp * gx, sm * B22 + By * sp * gy))

    def tip_velocity_f(self, X: float, Y: float) -> Vec2:
        """V_tip = s(ρ)(v_t t̂ − k_r δ n̂), rotated back to tip coordinates [m/s]."""
        (vx, vy), _ = self._local(X, Y)
        c, s = self.cos, self.sin
        return (c * vx - s * vy, s * vx + c * vy)

    def tip_jacobian_f(self, X: float, Y: float) -> Mat2:
        """A = R A_local Rᵀ [1/s]."""
        _, (a11, a12, a21, a22) = self._local(X, Y)
        c, s = self.cos, self.sin
        # R A
        b11, b12 = c * a11 - s * a21, c * a12 - s * a22
        b21, b22 = s * a11 + c * a21, s * a12 + c * a22
        # (R A) Rᵀ, Rᵀ = [[c, s], [−s, c]]
        return (b11 * c - b12 * s, b11 * s + b12 * c, b21 * c - b22 * s, b21 * s + b22 * c)


class PolylineField(VelocityField):
    """Converge to and circulate a closed polyline, smoothed by a Gaussian kernel.

    The polyline is resampled by arc length at spacing ≤ σ/4 into points p_i with unit tangents
    t_i (of their segment, following the vertex order) and arc-length weights Δs_i. At a tip
    point X, with w_i = Δs_i exp(−|X − p_i|²/(2σ²)):

        p̄ = Σ w_i p_i / Σ w_i,   T = Σ w_i t_i / Σ w_i,   t̂ = T/√(|T|² + τ²),
        V_tip = d v_t t̂ − k_r (I − t̂ t̂ᵀ)(X − p̄)

    (d = ±1 the sense, τ = 0.05 regularises t̂ where the tangents cancel, e.g. at the
    polygon's medial axis). On a straight stretch far from corners p̄ is the foot of the normal
    and the field is the circle law with the signed distance; corners are rounded on the scale σ.
    The field is C^∞; its Jacobian is numerical (:meth:`VelocityField.tip_jacobian_f`).

    Parameters
    ----------
    vertices : sequence of float
        Flat ``[X0, Y0, X1, Y1, ...]`` [m], at least 3 points, closed implicitly.
    smoothing : float
        σ [m].
    v_t, k_r, direction
        As :class:`CircleField`.

    """

    TAU = 0.05

    def __init__(self, vertices: tuple[float, ...] | list[float], smoothing: float, v_t: float,
                 k_r: float, direction: int = 1):
        v = np.asarray(vertices, dtype=float).reshape(-1, 2)
        if len(v) < 3:
            raise ValueError("a closed polyline needs at least 3 vertices")
        self.vertices = v
        self.sigma = float(smoothing)
        self.v_t = float(v_t)
        self.k_r = float(k_r)
        self.direction = 1.0 if direction >= 0 else -1.0
        pts, tans, ws = [], [], []
        h_max = self.sigma / 4.0
        for i in range(len(v)):
            a, b = v[i], v[(i + 1) % len(v)]
            seg = b - a
            L = float(np.hypot(*seg))
            m = max(1, int(math.ceil(L / h_max)))
            s = (np.arange(m) + 0.5) / m
            pts.append(a + s[:, None] * seg)
            tans.append(np.tile(seg / L, (m, 1)))
            ws.append(np.full(m, L / m))
        self._p = np.concatenate(pts)
        self._t = np.concatenate(tans)
        self._w = np.concatenate(ws)
        self._k = 0.5 / self.sigma**2
        self.fd_step = 1e-4 * self.sigma

    def path_points(self, n: int = 200) -> np.ndarray:
        """The smoothed path: the kernel mean p̄ at n points resampled along the polyline."""
        idx = np.linspace(0, len(self._p), n, endpoint=False).astype(int)
        out = np.empty((n, 2))
        for j, i in enumerate(idx):
            d2 = np.sum((self._p - self._p[i]) ** 2, axis=1) * self._k
            w = self._w * np.exp(-(d2 - d2.min()))
            out[j] = w @ self._p / w.sum()
        return out

    def tip_velocity_f(self, X: float, Y: float) -> Vec2:
        """V_tip = d v_t t̂ − k_r (I − t̂t̂ᵀ)(X − p̄) [m/s]."""
        dx = X - self._p[:, 0]
        dy = Y - self._p[:, 1]
        q = (dx * dx + dy * dy) * self._k
        w = self._w * np.exp(-(q - q.min()))
        sw = float(w.sum())
        px = float(w @ self._p[:, 0]) / sw
        py = float(w @ self._p[:, 1]) / sw
        Tx = float(w @ self._t[:, 0]) / sw
        Ty = float(w @ self._t[:, 1]) / sw
        inv = 1.0 / math.sqrt(Tx * Tx + Ty * Ty + self.TAU**2)
        tx, ty = Tx * inv, Ty * inv
        ex, ey = X - px, Y - py
        ed = ex * tx + ey * ty
        nx, ny = ex - ed * tx, ey - ed * ty
        vt = self.direction * self.v_t
        return (vt * tx - self.k_r * nx, vt * ty - self.k_r * ny)


def field_from_params(p) -> VelocityField:  # p: GuidanceParams (import cycle-free duck typing)
    """The velocity field selected by ``guidance.field``.

    Parameters
    ----------
    p : GuidanceParams
        Validated guidance parameters.

    Returns
    -------
    VelocityField

    """
    if p.field == "circle":
        return CircleField(p.circle.centre, p.circle.radius, p.v_t, p.k_r, p.direction,
                           p.core_radius)
    if p.field == "ellipse":
        e = p.ellipse
        return EllipseField(e.centre, e.semi_axes, e.angle, p.v_t, p.k_r, p.direction,
                            p.core_radius)
    if p.field == "polyline":
        return PolylineField(p.polyline.vertices, p.polyline.smoothing, p.v_t, p.k_r,
                             p.direction)
    raise ValueError(f"unknown field {p.field!r}")
