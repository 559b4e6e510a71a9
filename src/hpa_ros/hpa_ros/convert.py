"""Conversions between the core's values and standard ROS messages (see docs/interfaces.md).

Floats travel as IEEE doubles, so a round trip is exact. Stamps are integer nanoseconds; the
lock-step sample ``k`` at ``control_rate`` has the stamp :func:`sample_stamp_ns`.

Conventions:

* ``joint_states`` (``sensor_msgs/JointState``): names ``[pitch, reach]``, position ``q``
  [rad, m], velocity ``q̇`` [rad/s, m/s], effort the actuator generalized force ``F_a``
  [N·m, N] computed from the measured pressures.
* labelled stamped vector: a ``JointState`` whose ``name`` labels the values in ``position``
  (velocity and effort empty), used for pressures, flow commands and controller state.
* ``handle_wrench`` (``geometry_msgs/WrenchStamped``, frame ``hpa_base``): paper tip X →
  ``force.x``, paper Y (up) → ``force.z``.
* ``guidance_force``: ``JointState`` names ``[pitch, reach]``, ``effort`` = F_guide.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from hpa_core.sensors import PRESSURE_NAMES, Measurement
from sensor_msgs.msg import JointState

from .topics import FLOW_NAMES, FRAME, JOINT_NAMES

__all__ = [
    "ns_to_time", "time_to_ns", "stamp_seconds", "sample_stamp_ns", "measurement_to_msgs",
    "msgs_to_measurement",
    "labelled", "flow_command", "guidance_force", "controller_state", "labelled_values",
]

NS = 1_000_000_000


def ns_to_time(ns: int) -> Time:
    """Integer nanoseconds to ``builtin_interfaces/Time``."""
    sec, nsec = divmod(int(ns), NS)
    return Time(sec=sec, nanosec=nsec)


def time_to_ns(t: Time) -> int:
    """``builtin_interfaces/Time`` to integer nanoseconds."""
    return int(t.sec) * NS + int(t.nanosec)


def stamp_seconds(ns: int) -> float:
    """A stamp [ns] as the sample time t [s] every consumer computes with: ``ns / 1e9``.

    Integer true division, correctly rounded (also for epoch stamps beyond 2^53 ns). The
    one conversion: the controller and guidance nodes (through :func:`msgs_to_measurement`),
    the lock-step in-process loop of the plant and the driver (``PortLoop.tick(t=...)``) and
    a bag replay all take t from the stamp with it, so an in-process bag replays bit for bit.
    """
    return int(ns) / NS


def sample_stamp_ns(k: int, control_rate: float) -> int:
    """Stamp of sample ``k``: ``round(k dt · 1e9)`` with ``dt = 1/control_rate``."""
    return int(round(k * (1.0 / control_rate) * 1e9))


def measurement_to_msgs(m: Measurement, stamp: Time, F_a: Sequence[float]
                        ) -> tuple[JointState, JointState, WrenchStamped]:
    """A sensor sample as (joint_states, pressures, handle_wrench), all with ``stamp``."""
    js = JointState()
    js.header.stamp = stamp
    js.header.frame_id = FRAME
    js.name = list(JOINT_NAMES)
    js.position = [float(m.q[0]), float(m.q[1])]
    js.velocity = [float(m.qd[0]), float(m.qd[1])]
    js.effort = [float(F_a[0]), float(F_a[1])]
    pr = labelled(stamp, PRESSURE_NAMES, m.pressures)
    wr = WrenchStamped()
    wr.header.stamp = stamp
    wr.header.frame_id = FRAME
    wr.wrench.force.x = float(m.F_handle[0])
    wr.wrench.force.z = float(m.F_handle[1])
    return js, pr, wr


def msgs_to_measurement(js: JointState, pr: JointState, wr: WrenchStamped) -> Measurement:
    """Inverse of :func:`measurement_to_msgs` (validate the messages first, see inputs)."""
    q = labelled_values(js, JOINT_NAMES, "position")
    qd = labelled_values(js, JOINT_NAMES, "velocity")
    P = labelled_values(pr, PRESSURE_NAMES, "position")
    t = stamp_seconds(time_to_ns(js.header.stamp))
    return Measurement(t, (q[0], q[1]), (qd[0], qd[1]), (P[0], P[1], P[2], P[3]),
                       (float(wr.wrench.force.x), float(wr.wrench.force.z)))


def labelled(stamp: Time, names: Sequence[str], values: Sequence[float],
             field: str = "position") -> JointState:
    """A labelled stamped vector: ``JointState`` with ``names`` and the values in ``field``."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    setattr(msg, field, [float(v) for v in values])
    return msg


def labelled_values(msg: JointState, names: Sequence[str], field: str = "position"
                    ) -> list[float]:
    """Values of ``field`` in the order of ``names`` (the message may list them permuted)."""
    vals = getattr(msg, field)
    if list(msg.name) == list(names):
        return [float(v) for v in vals]
    index = {n: i for i, n in enumerate(msg.name)}
    return [float(vals[index[n]]) for n in names]


def flow_command(stamp: Time, Q_theta: float, Q_x: float) -> JointState:
    """Flow command [m³/s]; ``stamp`` is the stamp of the state sample it answers."""
    return labelled(stamp, FLOW_NAMES, (Q_theta, Q_x))


def guidance_force(stamp: Time, F_guide: Sequence[float]) -> JointState:
    """Guidance generalized force [N·m, N] in ``effort``."""
    return labelled(stamp, JOINT_NAMES, F_guide, field="effort")


def controller_state(stamp: Time, flat: Mapping[str, float]) -> JointState:
    """Controller state: names = ``ControllerOutput.flat()`` keys, values in ``position``."""
    return labelled(stamp, list(flat), list(flat.values()))
