"""What a driver of this rig must show, from the rig's parameter files (ROS-free).

The configuration is read by the core's loader (:func:`hpa_core.loader.read`, the path every
node and tool loads through), so the checker expects exactly what the controller's model
of the rig says: the control rate, the device limits, the pressure range, the gravity
torque and the actuator force of eq. (2), and how fast a flow moves each joint.

Sign convention of the flows (verified in the core, not assumed): the plant's pressure
dynamics (5), (7)-(8) (:meth:`hpa_core.plant.PlantModel.deriv`) are
``dP_θ/dt = β/V_1 (Q_θ − A_1 J_A θ̇ − q_relief)`` and
``dP_m1/dt = β/V_m (Q_m1 − (D_m/r_m) ẋ − q_relief)`` with the valve delivering
``Q_m1 = Q_x`` into motor side 1 (:meth:`hpa_core.devices.ServoValve.spool_command`), and the
controller's flows (25)-(26) feed the velocity forward as ``Q_θ = A_1 J_A θ̇_v``,
``Q_x = (D_m/r_m) ẋ_v``. So at steady pressure a flow moves its joint in the **positive**
joint direction at ``θ̇ = Q_θ / (A_1 J_A(θ))`` [rad/s] and ``ẋ = Q_x r_m / D_m`` [m/s]
(J_A > 0 over the travel). ``tests/driver_check/test_expect.py`` checks this against the
simulated rig.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from hpa_core.actuators import Actuators
from hpa_core.arm import Arm
from hpa_core.config import RigConfig
from hpa_core.fluid import Fluid
from hpa_core.hardware import DeviceLimits
from hpa_core.loader import parse_override, read
from hpa_core.setup_run import default_files

__all__ = ["Expectation", "load_expectation"]

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class Expectation:
    """The figures a conforming driver of one rig must reproduce.

    Attributes
    ----------
    rig : RigConfig
        The rig's physics (the controller's model of it).
    control_rate : float
        ``loop.rate`` [Hz]: one sample per period.
    limits : DeviceLimits
        Flow limits, hard stops, relief pressure.
    p_floor : float
        Vapour pressure floor (gauge) [Pa].
    command_timeout : float
        ``plant.command_timeout`` of the files [s] (used when the driver has no parameter
        service to ask).
    command_source : str
        ``plant.command_source`` of the files (the node the driver accepts commands from).
    future_tolerance : float
        ``timing.future_tolerance`` [s]: the receivers reject stamps further ahead.
    files : tuple of str
        The parameter files read.

    """

    rig: RigConfig
    control_rate: float
    limits: DeviceLimits
    p_floor: float
    command_timeout: float
    command_source: str
    future_tolerance: float
    files: tuple[str, ...] = ()

    @property
    def period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_rate

    @cached_property
    def _arm(self) -> Arm:
        return Arm(self.rig.arm, self.rig.motor)

    @cached_property
    def _act(self) -> Actuators:
        return Actuators.from_config(self.rig.cylinder, self.rig.motor, self.rig.arm)

    def gravity(self, q: Vec2) -> Vec2:
        """Gravity generalized force G_p(q) [N·m, N] the actuators must hold (eq. (1))."""
        return self._arm.G_f(q[0], q[1])

    def actuator_force(self, q: Vec2, pressures: Sequence[float]) -> Vec2:
        """F_a from the measured pressures, eq. (2) [N·m, N].

        ``pressures`` in the order of :data:`hpa_core.sensors.PRESSURE_NAMES` (cap, rod,
        motor a, motor b) [Pa]; the rod side is the rail pressure ``cylinder.P_T`` of the
        model, as in the controller.
        """
        return self._act.force_f(q[0], pressures[0], pressures[2], pressures[3])

    def holding_pressure(self, q: Vec2) -> float:
        """Cap pressure whose cylinder force holds the gravity torque at q, eq. (27) [Pa]."""
        return self._act.cylinder.pressure_for_torque(self.gravity(q)[0], q[0])

    def human_force(self, q: Vec2, F_handle: Vec2) -> Vec2:
        """J_tipᵀ F_handle: the person's generalized force [N·m, N] (tip X, Y force [N])."""
        a, b, c, d = self._arm.J_tip_f(q[0], q[1])
        return (a * F_handle[0] + c * F_handle[1], b * F_handle[0] + d * F_handle[1])

    def speed_per_flow(self, q: Vec2) -> Vec2:
        """Steady joint speed per unit flow at pose q: 1/(A_1 J_A(θ)) [rad/m³], r_m/D_m [1/m²].

        Positive: a positive flow moves the joint in the positive direction (module docstring).
        """
        act = self._act
        return (1.0 / (self.rig.cylinder.A_1 * act.cylinder.J_A(q[0])),
                1.0 / act.motor.flow_per_speed)

    def flow_for_speed(self, q: Vec2, speed: Vec2) -> Vec2:
        """Flows [m³/s] that move the joints at ``speed`` [rad/s, m/s] at pose q."""
        k = self.speed_per_flow(q)
        return (speed[0] / k[0], speed[1] / k[1])

    def travel_margin(self, q: Vec2) -> Vec2:
        """Distance to the nearer hard stop of each joint [rad, m] (negative beyond it)."""
        lim = self.limits
        return (min(q[0] - lim.theta_range[0], lim.theta_range[1] - q[0]),
                min(q[1] - lim.x_range[0], lim.x_range[1] - q[1]))


def load_expectation(scenario: str = "hold", files: Sequence[str | Path] = (),
                     overrides: Sequence[str] | Mapping[str, Any] = (),
                     node: str = "/hpa/plant") -> Expectation:
    """The expectation of the rig of ``scenario``'s default files plus ``files`` and ``-p``.

    Parameters
    ----------
    scenario : str
        Scenario name or YAML path: its :func:`hpa_core.setup_run.default_files` (rig,
        controller, guidance, scenario) are read first.
    files : sequence of paths
        More ROS parameter files (a lab's ``my_rig.yaml``), later ones winning.
    overrides : sequence of ``name:=value`` or a mapping
        Merged last.
    node : str
        The driver's fully qualified node name: only the file sections that apply to it.

    Raises
    ------
    hpa_core.params.ConfigError
        An unknown parameter, a wrong value (naming it and its origin), a missing file.
    FileNotFoundError
        No such scenario.

    """
    items = (overrides.items() if isinstance(overrides, Mapping)
             else [parse_override(o) for o in overrides])
    all_files = [*default_files(scenario), *files]
    params = read(all_files, items, node=node)
    rig = params.section("rig")
    loop = params.section("loop")
    plant = params.section("plant")
    timing = params.section("timing")
    return Expectation(rig=rig, control_rate=loop.rate,
                       limits=DeviceLimits.from_rig(rig),
                       p_floor=Fluid(rig.fluid).p_floor,
                       command_timeout=plant.command_timeout,
                       command_source=plant.command_source,
                       future_tolerance=timing.future_tolerance,
                       files=tuple(str(f) for f in all_files))
