"""Configuration schema of the guidance: PVFC (equations.md §4) and obstacle avoidance (§5).

The ``guidance`` section of the merged ROS-parameter tree (``config/guidance.yaml``, which a
scenario file may override) is validated by :mod:`hpa_core.loader` into a frozen
:class:`GuidanceParams` (``RunConfig.guidance``). Checks that need the rig (the field
energy bound behind Ē of (40)) are done by :class:`hpa_core.guidance.Guidance`, which raises
:class:`ConfigError` naming ``guidance.E_bar``.

Obstacles are one flat list of 6-tuples ``[X, Y, radius, strength, decay, range, ...]``
(ROS parameters have no lists of records): centre [m], radius r_o [m], strength η [J], decay
length λ [m] and range of influence s_r [m] of U = η/(e^{s/λ} − 1)·(1 − (s/s_r)²)², s the
clearance; see :mod:`hpa_core.obstacles`.
"""

from __future__ import annotations

from dataclasses import dataclass

from .params import ConfigError, param, safety_section

FIELD_KINDS = ("circle", "ellipse", "polyline")
FLYWHEEL_INIT = ("matched", "zero", "charged")
OBSTACLE_WIDTH = 6  # X, Y, radius, strength, decay, range


@dataclass(frozen=True)
class CircleFieldParams:
    """The paper's circle (Fig. 4): converge to and circulate a circle in tip coordinates."""

    centre: tuple = param("m", "circle centre (tip X, Y)", -5, 5, length=2,
                          default=(0.64063, 0.10997))
    radius: float = param("m", "circle radius R", 0, 2, lo_open=True, default=0.1)


@dataclass(frozen=True)
class EllipseFieldParams:
    """An ellipse: the same field law on the level sets of the normalised elliptic radius."""

    centre: tuple = param("m", "ellipse centre (tip X, Y)", -5, 5, length=2,
                          default=(0.64063, 0.10997))
    semi_axes: tuple = param("m", "semi-axes (a along the rotated X axis, b)", 0, 2, length=2,
                             default=(0.14, 0.08))
    angle: float = param("rad", "rotation of the a axis from the tip X axis", -7, 7,
                         default=0.0)

    def validate(self, prefix: str) -> None:
        """Semi-axes must be positive."""
        if min(self.semi_axes) <= 0.0:
            raise ConfigError(prefix + "semi_axes", f"must be > 0, got {list(self.semi_axes)}")


@dataclass(frozen=True)
class PolylineFieldParams:
    """A closed polyline, smoothed by a Gaussian kernel along its arc length."""

    vertices: tuple = param("m", "closed polyline vertices, flat [X0, Y0, X1, Y1, ...] "
                            "(at least 3 points; the last joins the first)", -5, 5,
                            default=(0.56, 0.03, 0.72, 0.03, 0.72, 0.19, 0.56, 0.19))
    smoothing: float = param("m", "Gaussian kernel width sigma (rounds corners on this scale)",
                             0, 1, lo_open=True, default=0.02)

    def validate(self, prefix: str) -> None:
        """At least three distinct vertices, an even number of coordinates."""
        v = self.vertices
        if len(v) % 2 or len(v) < 6:
            raise ConfigError(prefix + "vertices",
                              f"needs an even number >= 6 of coordinates, got {len(v)}")
        pts = list(zip(v[0::2], v[1::2], strict=True))
        n = len(pts)
        for i in range(n):
            a, b = pts[i], pts[(i + 1) % n]
            if (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 < 1e-12:
                raise ConfigError(prefix + "vertices", f"vertex {i} repeats vertex {(i + 1) % n}")


@safety_section
@dataclass(frozen=True)
class GuidanceParams:
    """Passive velocity field control and obstacle avoidance, equations.md §4-§5.

    Ē (40) is ``E_bar`` when it is > 0, else ``E_bar_factor`` × max ½ VᵀM_L V over a
    ``grid_points`` × ``grid_points`` grid of the rig's joint travel. γ (48) is ``gamma`` when
    it is non-zero, else ``gamma_rate`` / (4 Ē), so that ``gamma_rate`` = 4γĒ [1/s].
    """

    enabled_pvfc: bool = param("-", "passive velocity field control on/off")
    enabled_obstacles: bool = param("-", "obstacle-avoidance potential on/off")
    field: str = param("-", "desired velocity field V(q)", choices=FIELD_KINDS)
    direction: int = param("-", "sense of circulation: +1 counter-clockwise in tip (X, Y) "
                           "(polyline: vertex order), -1 the other way", -1, 1)
    v_t: float = param("m/s", "tangential speed of the field along the path", 0, 10,
                       lo_open=True)
    k_r: float = param("1/s", "convergence gain: V_tip = v_t u_t - k_r (r - R) u_r", 0, 1e3)
    M_F: float = param("kg*m^2", "inertia of the virtual flywheel (34)", 0, 1e4, lo_open=True)
    E_bar: float = param("J", "augmented energy level E_bar of (40); 0: E_bar_factor x max of "
                         "1/2 V^T M_L V over the workspace", 0, 1e6)
    E_bar_factor: float = param("-", "E_bar / max(1/2 V^T M_L V) when E_bar is 0", 1, 1e3,
                                lo_open=True)
    gamma: float = param("1/(J*s)", "feedback gain gamma of (47)-(48); 0: gamma_rate/(4 E_bar). "
                         "Its sign picks the sense beta = sign(gamma) sqrt(k/E_bar) (54)",
                         -1e3, 1e3)
    gamma_rate: float = param("1/s", "4 gamma E_bar when gamma is 0", -1e3, 1e3)
    core_radius: float = param("m", "regularisation length of the field's direction near the "
                               "path centre, where u_r is undefined", 0, 1, lo_open=True,
                               default=1e-3)
    circle: CircleFieldParams = CircleFieldParams()
    ellipse: EllipseFieldParams = EllipseFieldParams()
    polyline: PolylineFieldParams = PolylineFieldParams()
    grid_points: int = param("-", "points per joint axis of the workspace grid checking E_bar",
                             3, 1000, default=41)
    flywheel_init: str = param(
        "-", "initial flywheel speed: matched = beta_0 V_F(q_0) with beta_0 = "
        "sign(gamma) min(1, sqrt(k_L0 / (1/2 V^T M_L V))); zero; charged = sign(gamma) V_F(q_0)",
        choices=FLYWHEEL_INIT, default="matched")
    obstacles: tuple = param("m | m | m | J | m | m", "circular obstacles in tip coordinates, "
                             "flat [X, Y, radius, strength, decay, range, ...]", -1e6, 1e6,
                             default=())
    min_clearance: float = param("m", "clearance below which U_oa is continued linearly (C1), "
                                 "so it stays finite if the tip is ever inside", 0, 0.1,
                                 lo_open=True, default=1e-4)

    def validate(self, prefix: str) -> None:
        """Cross-field checks."""
        if self.direction not in (-1, 1):
            raise ConfigError(prefix + "direction", f"must be +1 or -1, got {self.direction}")
        if self.enabled_pvfc and self.gamma == 0.0 and self.gamma_rate == 0.0:
            raise ConfigError(prefix + "gamma_rate", "gamma and gamma_rate cannot both be 0")
        ob = self.obstacles
        if len(ob) % OBSTACLE_WIDTH:
            raise ConfigError(prefix + "obstacles",
                              f"needs groups of {OBSTACLE_WIDTH} numbers "
                              "[X, Y, radius, strength, decay, range], got "
                              f"{len(ob)} numbers")
        names = ("radius", "strength", "decay", "range")
        for i in range(len(ob) // OBSTACLE_WIDTH):
            row = ob[OBSTACLE_WIDTH * i: OBSTACLE_WIDTH * (i + 1)]
            for name, v in zip(names, row[2:], strict=True):
                if not v > 0.0:
                    raise ConfigError(prefix + "obstacles",
                                      f"obstacle {i}: {name} must be > 0, got {v}")
        if self.enabled_obstacles and not ob:
            raise ConfigError(prefix + "obstacles", "enabled_obstacles needs at least one")

    def obstacle_rows(self) -> list[tuple[float, ...]]:
        """The obstacles as ``(X, Y, radius, strength, decay, range)`` tuples."""
        w = OBSTACLE_WIDTH
        return [tuple(self.obstacles[w * i: w * (i + 1)]) for i in range(len(self.obstacles) // w)]
