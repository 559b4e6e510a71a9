"""Configuration schema of the rig, the scenario, the controller and the guidance.

All values are SI. Files are ROS 2 parameter YAML (``/**: ros__parameters: {...}``) so the
same file feeds the offline simulator and ``--ros-args --params-file`` of the nodes. Several
files are merged in order (later keys win) and validated by :mod:`hpa_core.loader`, the one
path every tool and node loads its configuration through. Settings of the ROS nodes only
(watchdogs, timing) are not here but in ``hpa_ros.schema``.
Pressures are gauge pressures [Pa] throughout.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .params import ConfigError, param, safety_section
from .ros_yaml import parse_yaml  # noqa: F401 - the one YAML parser, importable from here too

INF = math.inf


def _spd2(name: str, m: tuple[float, ...]) -> None:
    """Raise unless the row-major 2×2 matrix ``m`` is symmetric positive definite."""
    a, b, c, d = m
    if abs(b - c) > 1e-12 * max(1.0, abs(a), abs(d)):
        raise ConfigError(name, f"must be symmetric, got [[{a}, {b}], [{c}, {d}]]")
    if not (a > 0 and a * d - b * c > 0):
        raise ConfigError(name, f"must be positive definite, got [[{a}, {b}], [{c}, {d}]]")


# --------------------------------------------------------------------------- rig (plant) ----
@dataclass(frozen=True)
class ArmParams:
    """Polar pitch-reach arm of equations.md §1."""

    I_0: float = param("kg*m^2", "pitch base inertia about the pivot", 0, 1e3, lo_open=True)
    m0_l0: float = param("kg*m", "pitch base gravity moment arm m_0 l_0", 0, 1e3)
    m_x: float = param("kg", "reach carriage mass", 0, 1e3, lo_open=True)
    J_m: float = param("kg*m^2", "reach motor and pulley inertia", 0, 10)
    g: float = param("m/s^2", "gravitational acceleration", 0, 20)
    theta_min: float = param("rad", "lower pitch hard stop", -1.5, 1.5, safety=True)
    theta_max: float = param("rad", "upper pitch hard stop", -1.5, 1.5, safety=True)
    x_min: float = param("m", "shortest reach (hard stop)", 0, 5, lo_open=True, safety=True)
    x_max: float = param("m", "longest reach (hard stop)", 0, 5, lo_open=True, safety=True)
    rated_payload: float = param(
        "kg", "rated payload at the tip: the controller's F_E1_hat bound is derived from it, so "
        "any payload up to it is held with V_E -> 0 (a heavier one saturates the estimate)",
        0, 1e3, default=15.0, safety=True)

    def validate(self, prefix: str) -> None:
        """Cross-field checks."""
        if not self.theta_min < self.theta_max:
            raise ConfigError(prefix + "theta_max", "must be greater than theta_min")
        if not self.x_min < self.x_max:
            raise ConfigError(prefix + "x_max", "must be greater than x_min")


@dataclass(frozen=True)
class CylinderParams:
    """Single-rod pitch cylinder, eqs. (3), (5), (6)."""

    A_1: float = param("m^2", "cap-side piston area", 0, 0.1, lo_open=True)
    A_2: float = param("m^2", "rod-side annulus area", 0, 0.1, lo_open=True)
    a: float = param("m", "pivot to cylinder base pin distance", 0, 5, lo_open=True)
    b: float = param("m", "pivot to cylinder rod pin distance", 0, 5, lo_open=True)
    theta_0: float = param("rad", "pin angle offset: L_c uses cos(theta + theta_0)", 0, math.pi,
                           lo_open=True, hi_open=True)
    V_10: float = param("m^3", "cap-side dead volume (hose and ports)", 0, 0.1, lo_open=True)
    P_T: float = param("Pa", "rod-side / tank rail pressure (gauge)", 0, 5e7)

    def validate(self, prefix: str) -> None:
        """Cross-field checks."""
        if self.A_2 >= self.A_1:
            raise ConfigError(prefix + "A_2", "rod-side area must be smaller than A_1")


@dataclass(frozen=True)
class MotorParams:
    """Reach motor and pulley, eqs. (4), (7)-(9)."""

    D_m: float = param("m^3/rad", "motor displacement", 0, 1e-3, lo_open=True)
    r_m: float = param("m", "pulley radius", 0, 1, lo_open=True)
    V_m: float = param("m^3", "fluid volume of each motor side incl. hose", 0, 0.1, lo_open=True)


@dataclass(frozen=True)
class FluidParams:
    """Bulk modulus model beta(P) (equations.md §1)."""

    model: str = param("-", "bulk modulus model", choices=("entrained_air", "constant"))
    E_l: float = param("Pa", "pure liquid bulk modulus", 1e7, 1e11)
    alpha: float = param("-", "entrained air volume fraction at atmospheric pressure", 0, 0.5)
    n: float = param("-", "polytropic index of the air", 1.0, 2.0)
    p_atm: float = param("Pa", "atmospheric pressure (absolute)", 1e4, 2e5)
    beta_const: float = param("Pa", "bulk modulus when model is constant", 1e7, 1e11)
    p_vapor_abs: float = param("Pa", "absolute pressure floor (vapour pressure)", 0, 1e5,
                               hi_open=True)


@safety_section
@dataclass(frozen=True)
class SupplyParams:
    """Supply and relief."""

    P_s: float = param("Pa", "servo valve supply pressure (gauge)", 0, 1e8, lo_open=True)
    P_relief: float = param("Pa", "relief valve cracking pressure of every chamber (the "
                            "simulated plant models the valve: Q = relief_gain max(0, P - "
                            "P_relief) to tank)", 0, 1e8, lo_open=True)
    relief_gain: float = param("m^3/(s*Pa)", "relief flow per Pa above cracking: a chamber fed "
                               "the largest inflow Q settles at most Q / relief_gain above "
                               "P_relief", 0, 1e-6, lo_open=True)


@safety_section
@dataclass(frozen=True)
class TransformerParams:
    """Hydraulic transformer feeding the pitch cap side: a lagged, limited flow source."""

    tau: float = param("s", "first-order lag time constant", 0, 1, lo_open=True)
    Q_max: float = param("m^3/s", "flow limit (symmetric)", 0, 1e-2, lo_open=True)


@safety_section
@dataclass(frozen=True)
class ValveParams:
    """Four-way servo valve of the reach motor: orifice equation and 2nd-order spool."""

    Q_rated: float = param("m^3/s", "rated flow at full spool", 0, 1e-2, lo_open=True)
    dp_rated: float = param("Pa", "total pressure drop (two edges) at rated flow", 0, 1e8,
                            lo_open=True)
    omega_n: float = param("rad/s", "spool natural frequency", 0, 1e5, lo_open=True)
    zeta: float = param("-", "spool damping ratio", 0, 5, lo_open=True)
    dp_min: float = param("Pa", "smallest edge drop used when inverting flow to spool", 0, 1e7,
                          lo_open=True)


@dataclass(frozen=True)
class FrictionParams:
    """Smoothed Coulomb plus viscous friction on the cylinder stroke and the motor shaft."""

    enabled: bool = param("-", "friction on/off")
    cyl_coulomb: float = param("N", "cylinder Coulomb force", 0, 1e5)
    cyl_viscous: float = param("N*s/m", "cylinder viscous coefficient", 0, 1e6)
    motor_coulomb: float = param("N*m", "motor Coulomb torque", 0, 1e3)
    motor_viscous: float = param("N*m*s/rad", "motor viscous coefficient", 0, 1e3)
    v_smooth: float = param("m/s", "cylinder tanh smoothing velocity", 0, 1, lo_open=True)
    w_smooth: float = param("rad/s", "motor tanh smoothing speed", 0, 10, lo_open=True)


@dataclass(frozen=True)
class StopParams:
    """Hard stops at the ends of travel as stiff unilateral spring-dampers."""

    k_theta: float = param("N*m/rad", "pitch stop stiffness", 0, 1e9, lo_open=True)
    b_theta: float = param("N*m*s/rad", "pitch stop damping", 0, 1e7)
    k_x: float = param("N/m", "reach stop stiffness", 0, 1e9, lo_open=True)
    b_x: float = param("N*s/m", "reach stop damping", 0, 1e7)


@safety_section
@dataclass(frozen=True)
class SensorParams:
    """Sensor noise (RMS, Gaussian, seeded) and quantization steps; 0 disables each."""

    noise_theta: float = param("rad", "pitch encoder noise RMS", 0, 1)
    noise_x: float = param("m", "reach encoder noise RMS", 0, 1)
    noise_theta_dot: float = param("rad/s", "pitch velocity noise RMS", 0, 10)
    noise_x_dot: float = param("m/s", "reach velocity noise RMS", 0, 10)
    noise_pressure: float = param("Pa", "pressure transducer noise RMS", 0, 1e6)
    noise_force: float = param("N", "handle force sensor noise RMS", 0, 100)
    quant_theta: float = param("rad", "pitch encoder resolution", 0, 1)
    quant_x: float = param("m", "reach encoder resolution", 0, 1)
    quant_pressure: float = param("Pa", "pressure ADC resolution", 0, 1e6)
    quant_force: float = param("N", "force ADC resolution", 0, 100)
    # input range checks (hpa_core.hardware.InputLimits): a sample outside them is rejected
    force_range: float = param(
        "N", "full scale of the handle force sensor: a handle force component beyond it is "
        "rejected as out of range", 0, 1e5, lo_open=True, default=500.0)
    travel_margin_theta: float = param(
        "rad", "pitch positions accepted beyond the hard stops (stop penetration, encoder "
        "noise)", 0, 1, default=0.1)
    travel_margin_x: float = param(
        "m", "reach positions accepted beyond the hard stops", 0, 1, default=0.05)
    speed_margin: float = param(
        "-", "velocities accepted up to this multiple of the device-limited speed "
        "(Q_max/(A_1 min J_A) pitch, Q_x_max r_m/D_m reach)", 1, 100, default=5.0)
    pressure_margin: float = param(
        "Pa", "pressures accepted from p_floor minus this to P_relief plus this (the relief "
        "valve is proportional: the pressure rises above cracking with its flow)", 0, 1e8,
        default=3.0e6)

    def exact(self) -> SensorParams:
        """These sensors without noise and quantization (the input-range settings kept)."""
        return dataclasses.replace(self, **{f.name: 0.0 for f in dataclasses.fields(self)
                                   if f.name.startswith(("noise_", "quant_"))})


@dataclass(frozen=True)
class RigConfig:
    """The physical HPA: arm, actuators, fluid, flow devices, friction, stops and sensors."""

    arm: ArmParams
    cylinder: CylinderParams
    motor: MotorParams
    fluid: FluidParams
    supply: SupplyParams
    transformer: TransformerParams
    valve: ValveParams
    friction: FrictionParams
    stops: StopParams
    sensors: SensorParams

    def validate(self, prefix: str) -> None:
        """The cylinder must push the pitch the same way over the whole travel: J_A > 0."""
        th0 = self.cylinder.theta_0
        if not (self.arm.theta_min + th0 > 0.0 and self.arm.theta_max + th0 < math.pi):
            raise ConfigError(prefix + "cylinder.theta_0",
                              f"theta + theta_0 must stay in (0, pi) over the pitch travel "
                              f"[{self.arm.theta_min}, {self.arm.theta_max}] rad (J_A > 0), got "
                              f"theta_0 = {th0}")


# --------------------------------------------------------------------------- scenario ------
PROFILE_KINDS = ("none", "constant", "step", "sine", "chirp", "multisine")


@dataclass(frozen=True)
class ProfileParams:
    """A scripted force profile F(t) = offset + amplitude * shape(t) inside [t_start, t_end]."""

    kind: str = param("-", "profile shape", choices=PROFILE_KINDS, default="none")
    frame: str = param("-", "tip: Cartesian handle force; joint: generalized force",
                       choices=("tip", "joint"), default="tip")
    amplitude: tuple = param("N", "amplitude per axis (tip X, Y or joint pitch, reach)",
                             -1e4, 1e4, length=2, default=(0.0, 0.0))
    offset: tuple = param("N", "constant part per axis", -1e4, 1e4, length=2,
                          default=(0.0, 0.0))
    frequency: float = param("Hz", "sine frequency", 0, 1e3, default=0.5)
    f0: float = param("Hz", "chirp / multisine lowest frequency", 0, 1e3, default=0.1)
    f1: float = param("Hz", "chirp / multisine highest frequency", 0, 1e3, default=2.0)
    phase: tuple = param("rad", "phase per axis (sine, chirp)", -10, 10, length=2,
                         default=(0.0, 0.0))
    components: int = param("-", "number of multisine components", 1, 200, default=8)
    seed: int = param("-", "multisine random phase seed", 0, 2**31 - 1, default=0)
    t_start: float = param("s", "profile starts (step time)", 0, 1e5, default=0.0)
    t_end: float = param("s", "profile ends", 0, 1e9, default=1e9)
    ramp: float = param("s", "smooth onset duration (cosine ramp) for sine/chirp/multisine",
                        0, 100, default=0.0)


OPERATOR_INTENTS = ("hold", "point_to_point", "circle", "push_toward", "push_along_velocity")


@dataclass(frozen=True)
class OperatorParams:
    """The person on the handle: a scripted profile or an impedance arm driven by an intent."""

    model: str = param("-", "none, profile (force on the handle) or impedance (arm model)",
                       choices=("none", "profile", "impedance"), default="none")
    profile: ProfileParams = ProfileParams()
    mass: float = param("kg", "hand and forearm mass", 0, 50, lo_open=True, default=2.0)
    damping: float = param("N*s/m", "arm damping toward the intent", 0, 1e4, default=30.0)
    stiffness: float = param("N/m", "arm stiffness toward the intent", 0, 1e5, default=300.0)
    grip_stiffness: float = param("N/m", "hand-handle contact and force sensor stiffness",
                                  0, 1e7, lo_open=True, default=2e4)
    grip_damping: float = param("N*s/m", "hand-handle contact damping", 0, 1e5, default=100.0)
    force_limit: float = param("N", "largest muscle force magnitude", 0, 1e4, lo_open=True,
                               default=40.0)
    intent: str = param("-", "what the person tries to do", choices=OPERATOR_INTENTS,
                        default="hold")
    target: tuple = param("m", "goal point of point_to_point / push_toward (tip X, Y)",
                          -5, 5, length=2, default=(0.65, 0.11))
    move_time: float = param("s", "duration of a point_to_point move (minimum jerk)",
                             0, 100, lo_open=True, default=2.0)
    start_time: float = param("s", "when the intent starts", 0, 1e5, default=0.0)
    circle_centre: tuple = param("m", "centre of the circle intent (tip X, Y)", -5, 5,
                                 length=2, default=(0.64, 0.11))
    circle_radius: float = param("m", "radius of the circle intent", 0, 2, lo_open=True,
                                 default=0.1)
    circle_period: float = param("s", "period of the circle intent", 0, 100, lo_open=True,
                                 default=6.0)
    push_force: float = param("N", "force of push_toward / push_along_velocity", 0, 1e4,
                              default=10.0)


@dataclass(frozen=True)
class EnvironmentParams:
    """What the machine touches or carries; none of it is measured by the controller."""

    payload_mass: float = param("kg", "payload rigidly held at the tip: a point mass with its "
                                "weight, inertia, Coriolis and centrifugal terms in the plant "
                                "(unknown to the controller)", 0, 1e3, default=0.0)
    payload_inertia: float = param("kg*m^2", "the payload's own moment of inertia about its "
                                   "centre (turns with the pitch)", 0, 1e3, default=0.0)
    wall_enabled: bool = param("-", "a planar contact wall in tip coordinates", default=False)
    wall_point: tuple = param("m", "a point on the wall (tip X, Y)", -5, 5, length=2,
                              default=(0.8, 0.0))
    wall_normal: tuple = param("-", "wall normal pointing into free space", -1, 1, length=2,
                               default=(-1.0, 0.0))
    wall_stiffness: float = param("N/m", "wall stiffness", 0, 1e8, lo_open=True, default=2e4)
    wall_damping: float = param("N*s/m", "wall damping while in contact", 0, 1e6,
                                default=50.0)
    external: ProfileParams = ProfileParams()

    def validate(self, prefix: str) -> None:
        """Cross-field checks."""
        if self.wall_enabled and math.hypot(*self.wall_normal) < 1e-6:
            raise ConfigError(prefix + "wall_normal", "must be a non-zero vector")


@dataclass(frozen=True)
class InitialParams:
    """Initial state of the plant."""

    theta: float = param("rad", "initial pitch", -1.5, 1.5, default=0.17)
    x: float = param("m", "initial reach", 0, 5, lo_open=True, default=0.65)
    theta_dot: float = param("rad/s", "initial pitch rate", -10, 10, default=0.0)
    x_dot: float = param("m/s", "initial reach rate", -10, 10, default=0.0)
    equilibrium_pressures: bool = param(
        "-", "start with the pressures that hold the arm against gravity", default=True)
    P_theta: float = param("Pa", "cap pressure if not at equilibrium", -2e5, 1e8, default=1e6)
    P_m1: float = param("Pa", "motor side 1 pressure if not at equilibrium", -2e5, 1e8,
                        default=3.5e6)
    P_m2: float = param("Pa", "motor side 2 pressure if not at equilibrium", -2e5, 1e8,
                        default=3.5e6)


@dataclass(frozen=True)
class LoopParams:
    """How the loop runs (``loop.*``): every node and tool mounts it, simulated or not."""

    rate: float = param("Hz", "control sample rate: the rig's sample period, the controller's "
                        "and the guidance's dt = 1/rate", 1, 1e5, default=1000.0)
    duration: float = param("s", "run length (the rig node ends the run after it; "
                            "plant.exit_at_end)", 0, 1e5, lo_open=True, default=5.0)
    controller: str = param("-", "which controller closes the loop (controller.kind: loop "
                            "takes this one)", choices=("passive", "baseline", "none"),
                            default="passive")
    guidance: bool = param("-", "add the guidance force (PVFC + obstacles): the guidance node "
                           "runs and the controller waits for / uses guidance_force",
                           default=False)

    @property
    def dt(self) -> float:
        """Control period 1/``rate`` [s]."""
        return 1.0 / self.rate

    @property
    def samples(self) -> int:
        """Control samples in ``duration``: round(duration / dt), dt = 1/``rate``."""
        return int(round(self.duration / self.dt))

    def validate(self, prefix: str) -> None:
        """Cross-field check: the run holds at least one control sample."""
        if self.samples < 1:
            raise ConfigError(prefix + "duration", f"{self.duration:g} s is shorter than one "
                              f"control period (1/{self.rate:g} s): no sample to run")


@dataclass(frozen=True)
class SimParams:
    """The simulated rig's integration, noise and loop-delay model (``scenario.sim.*``)."""

    substeps: int = param("-", "RK4 plant substeps per control period", 1, 1000, default=4)
    seed: int = param("-", "noise seed", 0, 2**31 - 1, default=0)
    sensor_delay: int = param("-", "sensor delay in control samples", 0, 100, default=0)
    delay_jitter: float = param("-", "loop delay model: probability per sample that the sample "
                                "arrives one sample late (hpa_core.loop_delay)", 0, 1, default=0.0)
    delay_drop: float = param("-", "loop delay model: probability per sample that the sample is "
                              "lost (the controller answers the previous one again)", 0, 1,
                              default=0.0)
    delay_burst: float = param("-", "loop delay model: probability per sample that a burst of "
                               "delay_burst_length samples delay_burst_extra samples late starts",
                               0, 1, default=0.0)
    delay_burst_length: int = param("-", "loop delay model: samples in a burst", 1, 10000,
                                    default=20)
    delay_burst_extra: int = param("-", "loop delay model: extra age of a burst's samples "
                                   "[samples]", 0, 100, default=2)
    delay_seed: int = param("-", "loop delay model: seed of the age sequence", 0, 2**31 - 1,
                            default=0)


@dataclass(frozen=True)
class ScenarioConfig:
    """The simulated world of one experiment (``scenario.*``).

    The operator, the environment, the initial state and the simulated rig's integration.
    Only the simulated rig and ``hpa-sim`` mount it; how the loop runs (rate, length,
    controller, guidance) is :class:`LoopParams`.
    """

    name: str = param("-", "scenario name", default="unnamed")
    description: str = param("-", "what the scenario shows", default="")
    sim: SimParams = SimParams()
    initial: InitialParams = InitialParams()
    operator: OperatorParams = OperatorParams()
    environment: EnvironmentParams = EnvironmentParams()


# --------------------------------------------------------------------------- loading -------
def deep_merge(dst: dict[str, Any], src: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``src`` into ``dst`` recursively (in place) and return ``dst``."""
    for k, v in src.items():
        if isinstance(v, Mapping) and isinstance(dst.get(k), dict):
            deep_merge(dst[k], v)
        elif isinstance(v, Mapping):
            dst[k] = deep_merge({}, v)
        else:
            dst[k] = v
    return dst


def config_dir() -> Path:
    """The workspace ``config/`` folder.

    In this order: ``$HPA_CONFIG``; the ``config/`` of the source tree this module lies in (a
    checkout, an editable install, or a ``colcon build`` inside the checkout); the installed
    copy ``share/hpa_core/config`` found through the ament index (a ``colcon build`` install
    or overlay with no source tree around it; ``setup.py`` installs it there).

    Returns
    -------
    Path
        The folder holding ``rig.yaml``, ``controller.yaml``, ``scenarios/`` ...

    Raises
    ------
    FileNotFoundError
        When none of the three is there.

    """
    import os

    env = os.environ.get("HPA_CONFIG")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config" / "rig.yaml").exists():
            return parent / "config"
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:  # no ament_index_python: only the two above
        pass
    else:
        try:
            installed = Path(get_package_share_directory("hpa_core")) / "config"
        except PackageNotFoundError:
            installed = None
        if installed is not None and (installed / "rig.yaml").exists():
            return installed
    raise FileNotFoundError("cannot find config/rig.yaml (no source tree, no installed "
                            "share/hpa_core/config on AMENT_PREFIX_PATH); set HPA_CONFIG")


def default_rig() -> RigConfig:
    """The reference rig from ``config/rig.yaml``."""
    from .loader import read

    return read([config_dir() / "rig.yaml"]).section("rig")


# --------------------------------------------------------------------------- controller ----
@dataclass(frozen=True)
class ModelErrorParams:
    """How far the controller's model of the rig is off: scale factors on the true rig values.

    The controller (and the baseline) computes its decomposition, gravity compensation, desired
    pressures, flow feed-forward and device-lag compensation from ``rig`` with these factors applied
    (:func:`hpa_core.setup_run.controller_model`); the simulated plant keeps the true values.
    All 1 (the default) is a perfect model. Used by robustness studies and sweeps.
    """

    inertia: float = param("-", "controller's I_0 and m_x over the rig's", 0.1, 10, default=1.0)
    bulk_modulus: float = param("-", "controller's E_l and beta_const over the rig's", 0.1, 10,
                                default=1.0)
    volumes: float = param("-", "controller's chamber volumes V_10 and V_m over the rig's",
                           0.1, 10, default=1.0)
    flow_gain: float = param("-", "controller's displacement-to-flow gains A_1 and D_m over the "
                             "rig's (the velocity feed-forward)", 0.1, 10, default=1.0)
    transformer_lag: float = param("-", "controller's transformer time constant tau over the rig's "
                                   "(its lag compensation)", 0.1, 10, default=1.0)
    valve_bandwidth: float = param("-", "controller's valve natural frequency omega_n over the rig's "
                                   "(its lag compensation)", 0.1, 10, default=1.0)

    def is_exact(self) -> bool:
        """True when every factor is 1."""
        return all(getattr(self, f.name) == 1.0 for f in dataclasses.fields(self))


@dataclass(frozen=True)
class PassivityLayerParams:
    """Discrete-time passivity layer at the external port of (57) (docs/theory.md §6.1).

    Observer: E = E_0 + Σ dt [(ρ+1) F_human + F̂_env]ᵀ q̇ from the controller's measured
    signals, F̂_env from a generalized-momentum observer of bandwidth ``environment_gain``, and
    the guidance's debt E_g = Σ −dt F_guideᵀ q̇ (what the arm has put into the guidance).
    Controller: below ``threshold`` the activity κ = (threshold − (E − max(0, E_g)))/threshold
    ∈ [0, 1] scales the amplification to (1 − κ) ρ (and, while E_g > 0, F_guide to
    (1 − κ) F_guide) and damps the virtual inertia with κ ``damping_rate`` M_v q̇_v.
    """

    enabled: bool = param("-", "passivity layer on (off: the controller is bit-identical to one "
                          "without it)", default=True)
    initial_energy: float = param("J", "initial observed energy E_0 of the human port: what "
                                  "the machine may return before the layer acts", 0, 10,
                                  default=0.05)
    threshold: float = param("J", "observed energy below which the layer acts; fully active at "
                             "0 J", 0, 10, lo_open=True, default=0.04)
    damping_rate: float = param("1/s", "damping of the virtual inertia at full activity: "
                                "-damping_rate M_v qd_v (capped at the control rate)",
                                0, 1e4, default=450.0)
    environment_gain: float = param("1/s", "bandwidth K of the environment observer (a "
                                    "generalized-momentum observer on the controller's arm "
                                    "model): its force estimate joins the observed port; 0 = "
                                    "the human port alone", 0, 1e4, default=300.0)


@safety_section
@dataclass(frozen=True)
class ControllerParams:
    """Virtual-coordination passivity-based controller, equations.md §3 (and the baseline)."""

    rho: float = param("-", "amplification: F_d = rho F_human, rendered gain rho + 1", 0, 1000)
    M_v: tuple = param("kg*m^2 | kg", "virtual inertia M_v, row-major 2x2, SPD", -1e4, 1e4,
                       length=4)
    shape_gain: tuple = param("N*m*s/rad | N*s/m", "shape damping lambda of (24), row-major 2x2, "
                              "SPD", -1e6, 1e6, length=4)
    lambda_p_theta: float = param("m^3/(s*Pa)", "pitch pressure-error gain lambda_p,theta (25)",
                                  0, 1e-6, lo_open=True)
    lambda_p_x: float = param("m^3/(s*Pa)", "reach pressure-error gain lambda_p,x (26)",
                              0, 1e-6, lo_open=True)
    sigma: float = param("N/m", "adaptation gain sigma of (29): d/dt F_E1_hat = sigma V_E",
                         0, 1e7, lo_open=True)
    F_E1_margin: float = param(
        "-", "projection bound of F_E1_hat = this factor x the largest |phi^T F_env| of the "
        "rated payload (arm.rated_payload) over the travel, plus the model's Coulomb friction "
        "share when friction_feedforward is off", 1, 100)
    gravity_compensation: bool = param("-", "add G(q) to w (32) so the person feels no gravity")
    pd_filter_tau: float = param("s", "time constant of the filtered numerical derivative of "
                                 "the desired pressures", 0, 1)
    kind: str = param("-", "which controller: loop = loop.controller, passive (the "
                      "paper's), baseline (direct force), none (zero flow)",
                      choices=("loop", "passive", "baseline", "none"), default="loop")
    limit_virtual_speed: bool = param(
        "-", "anti-windup: clip the virtual velocity to what the flow devices can deliver: "
        "(Q_max - |pressure-loop flow|) / (A_1 J_A) and (Q_rated - |pressure-loop flow|) "
        "r_m / D_m of the controller's model, every sample", default=True)
    virtual_speed_fraction: float = param(
        "-", "share k of that device-derived limit the virtual velocity may use (1: all of "
        "it)", 0, 1, lo_open=True, default=1.0)
    lag_compensation: bool = param(
        "-", "device-lag compensation: lead on the flow commands inverting the model's "
        "transformer lag (transformer.tau) and valve spool (valve.omega_n, valve.zeta)",
        default=True)
    lag_comp_max_gain_theta: float = param(
        "-", "high-frequency gain bound N of the transformer lead (1 + tau s)/(1 + tau s/N) "
        "(1: no lead)", 1, 1000, default=8.0)
    lag_comp_max_gain_x: float = param(
        "-", "high-frequency gain bound N of the valve lead (its spool poles moved to "
        "sqrt(N) omega_n; 1: no lead)", 1, 1000, default=32.0)
    friction_feedforward: bool = param(
        "-", "add the model's friction at the virtual velocity to F_E1_hat (phi^T F_fric(qd_v)); "
        "not in the paper", default=False)
    delay_margin: float = param(
        "s", "effective loop delay (delay + half a sample) up to which (57) holds without the "
        "passivity layer, measured for this tuning with python -m hpa_core.delay_margin; the "
        "controller node warns when its mode's expected delay exceeds it (0: not measured)",
        0, 1, default=0.0)
    pressure_lead: float = param(
        "s", "the measured pressures are extrapolated this far ahead with their rate over the "
        "last sample before the controller uses them (pressure_lead.py): the loop delay plus "
        "a quarter sample, e.g. 0.00125 for one sample at 1 kHz; 0 = as measured", 0, 0.05,
        default=0.0)
    pressure_lead_measured: bool = param(
        "-", "real time: also lead the measured pressures over each sample's own loop delay, "
        "measured from its stamp (the periods until the rig applies the answer, plus a "
        "quarter sample: pressure_lead.matched_lead); lock-step and offline measure no delay",
        default=False)
    model_error: ModelErrorParams = ModelErrorParams()
    passivity_layer: PassivityLayerParams = PassivityLayerParams()

    def validate(self, prefix: str) -> None:
        """M_v and the shape gain must be SPD."""
        _spd2(prefix + "M_v", self.M_v)
        _spd2(prefix + "shape_gain", self.shape_gain)
