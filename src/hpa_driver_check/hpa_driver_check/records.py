"""What the checker gathered, as plain records (ROS-free): the checks read only these.

The ROS side (:mod:`hpa_driver_check.probe`) turns every received message into one record
the moment it arrives; a unit test builds the same records by hand.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["JointRec", "PressureRec", "WrenchRec", "DiagRec", "Endpoint", "Move", "Transition",
           "Gathered"]

Vec2 = tuple[float, float]


@dataclass(frozen=True, slots=True)
class JointRec:
    """One ``joint_states`` message.

    Attributes
    ----------
    recv : float
        The checker's monotonic clock at receipt [s].
    age : float
        The checker's ROS time at receipt minus the stamp [s].
    stamp_ns : int
        Header stamp [ns].
    frame : str
        ``header.frame_id``.
    problem : str or None
        Why the suite's input check (:func:`hpa_ros.inputs.joint_state_problem`) rejects it
        (``names``, ``length``, ``non_finite``), None when valid.
    q, qd : tuple of 2 floats or None
        Position [rad, m] and velocity [rad/s, m/s] by name (None when invalid).
    effort : tuple of 2 floats or None
        F_a [N·m, N] (None when empty or invalid).

    """

    recv: float
    age: float
    stamp_ns: int
    frame: str
    problem: str | None
    q: Vec2 | None = None
    qd: Vec2 | None = None
    effort: Vec2 | None = None
    names: tuple[str, ...] = ()  # only when problem == "names"


@dataclass(frozen=True, slots=True)
class PressureRec:
    """One ``pressures`` message: gauge pressures [Pa] in PRESSURE_NAMES order (or None)."""

    recv: float
    age: float
    stamp_ns: int
    problem: str | None
    P: tuple[float, float, float, float] | None = None
    names: tuple[str, ...] = ()  # only when problem == "names"


@dataclass(frozen=True, slots=True)
class WrenchRec:
    """One ``handle_wrench`` message: the handle force (tip X, tip Y) [N] (or None)."""

    recv: float
    age: float
    stamp_ns: int
    frame: str
    problem: str | None
    F: Vec2 | None = None


@dataclass(frozen=True, slots=True)
class DiagRec:
    """One status of a ``/diagnostics`` array (level: 0 OK, 1 WARN, 2 ERROR, 3 STALE)."""

    recv: float
    name: str
    level: int
    message: str


@dataclass(frozen=True, slots=True)
class Endpoint:
    """A publisher or subscription in the ROS graph."""

    node: str       # fully qualified node name
    type: str       # "sensor_msgs/msg/JointState"
    reliable: bool


@dataclass(frozen=True, slots=True)
class Move:
    """One commanded test motion: ``joint`` 0 (pitch) or 1 (reach), the sign of the flow.

    ``flow`` [m³/s] and ``expected`` [rad/s or m/s] (from the rig model) are signed;
    [t0, t1] is when the flow was commanded (monotonic clock [s]); ``skipped`` says why the
    motion was not commanded (too close to a hard stop), else empty.
    """

    joint: int
    sign: int
    flow: float
    expected: float
    t0: float
    t1: float
    skipped: str = ""
    phase: str = "direction"


@dataclass(frozen=True, slots=True)
class Transition:
    """One lifecycle transition: what was asked, the state expected and reached."""

    name: str
    expected: str
    reached: str
    detail: str = ""

    @property
    def ok(self) -> bool:
        """Whether the expected state was reached."""
        return self.reached == self.expected


@dataclass
class Gathered:
    """Everything one run gathered (the probe fills it; the checks read it)."""

    driver: str = "/hpa/plant"
    expected_frame: str = "hpa_base"
    #: the driver's watchdog timeout [s] and where it came from (parameter service, option,
    #: the parameter files)
    command_timeout: float = 0.05
    command_timeout_from: str = "the parameter files"
    #: prefix of the driver's /diagnostics status names ("hpa_plant")
    diag_prefix: str = ""

    joints: list[JointRec] = field(default_factory=list)
    pressures: list[PressureRec] = field(default_factory=list)
    wrenches: list[WrenchRec] = field(default_factory=list)
    diagnostics: list[DiagRec] = field(default_factory=list)
    publishers: dict[str, list[Endpoint]] = field(default_factory=dict)
    command_subscribers: list[Endpoint] = field(default_factory=list)
    moves: list[Move] = field(default_factory=list)
    transitions: list[Transition] = field(default_factory=list)
    #: phase name -> (t0, t1) on the monotonic clock
    phases: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: monotonic time of the last command published before the watchdog silence
    watchdog_last_command: float | None = None
    #: monotonic time the second flow_command publisher was created
    intruder_created: float | None = None
    #: driver parameters read through its parameter service (name -> value)
    driver_params: dict[str, object] = field(default_factory=dict)
    #: why something could not run: phase -> reason
    skipped: dict[str, str] = field(default_factory=dict)

    def joints_between(self, t0: float, t1: float) -> list[JointRec]:
        """The joint_states records received in [t0, t1]."""
        return [r for r in self.joints if t0 <= r.recv <= t1]

    def in_phase(self, records: list, phase: str) -> list:
        """The records of ``records`` received during ``phase`` (empty if it did not run)."""
        if phase not in self.phases:
            return []
        t0, t1 = self.phases[phase]
        return [r for r in records if t0 <= r.recv <= t1]
