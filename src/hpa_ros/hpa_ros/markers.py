"""``visualization_msgs/MarkerArray`` builders in frame ``hpa_base``.

The arm moves in the paper's vertical plane (X along the reach at θ = 0, Y up); in
``hpa_base`` that plane is x–z: paper (X, Y) → (x, z), y = 0. Geometry comes from the core
(:meth:`hpa_core.arm.Arm.tip_f`); these helpers only draw.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .topics import FRAME

__all__ = ["plane_point", "arm_markers", "path_marker", "circle_markers", "FORCE_SCALE"]

#: Length of the handle force arrow per newton [m/N].
FORCE_SCALE = 0.01


def plane_point(X: float, Y: float) -> Point:
    """Paper-plane point (X, Y) [m] → ``hpa_base`` point (x = X, y = 0, z = Y)."""
    return Point(x=float(X), y=0.0, z=float(Y))


def _marker(stamp: Time, ns: str, mid: int, kind: int, rgba: Sequence[float]) -> Marker:
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = FRAME
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    return m


def arm_markers(stamp: Time, tip: Sequence[float], F_handle: Sequence[float],
                base_height: float = 0.3) -> MarkerArray:
    """Arm links (base post, pivot to tip), the handle and the handle force arrow."""
    arr = MarkerArray()
    links = _marker(stamp, "arm", 0, Marker.LINE_STRIP, (0.2, 0.4, 0.9, 1.0))
    links.scale.x = 0.03
    links.points = [plane_point(0.0, -base_height), plane_point(0.0, 0.0),
                    plane_point(tip[0], tip[1])]
    handle = _marker(stamp, "arm", 1, Marker.SPHERE, (0.9, 0.6, 0.1, 1.0))
    handle.pose.position = plane_point(tip[0], tip[1])
    handle.scale.x = handle.scale.y = handle.scale.z = 0.05
    force = _marker(stamp, "handle_force", 0, Marker.ARROW, (0.9, 0.1, 0.1, 1.0))
    force.scale.x, force.scale.y, force.scale.z = 0.01, 0.02, 0.03
    force.points = [plane_point(tip[0], tip[1]),
                    plane_point(tip[0] + FORCE_SCALE * F_handle[0],
                                tip[1] + FORCE_SCALE * F_handle[1])]
    arr.markers = [links, handle, force]
    return arr


def path_marker(stamp: Time, points: Iterable[Sequence[float]], ns: str = "guidance_path",
                mid: int = 0) -> Marker:
    """A line through paper-plane points (X, Y)."""
    m = _marker(stamp, ns, mid, Marker.LINE_STRIP, (0.1, 0.8, 0.2, 0.8))
    m.scale.x = 0.005
    m.points = [plane_point(p[0], p[1]) for p in points]
    return m


def circle_markers(stamp: Time, circles: Iterable[tuple[Sequence[float], float]],
                   ns: str = "obstacles") -> list[Marker]:
    """Cylinders (axis along y) of the given (centre (X, Y), radius) in the plane."""
    out = []
    for i, (c, r) in enumerate(circles):
        m = _marker(stamp, ns, i, Marker.CYLINDER, (0.8, 0.1, 0.1, 0.5))
        m.pose.position = plane_point(c[0], c[1])
        # rotate the cylinder axis (z) onto y: 90° about x
        m.pose.orientation.x = 0.7071067811865476
        m.pose.orientation.w = 0.7071067811865476
        m.scale.x = m.scale.y = 2.0 * float(r)
        m.scale.z = 0.02
        out.append(m)
    return out
