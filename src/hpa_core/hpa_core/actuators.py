"""Hydraulic actuators: the pinned pitch cylinder and the reach motor, eqs. (2)-(9).

Cylinder pinned at distances a and b from the pitch pivot (equations.md §1)::

    L_c(θ) = √(a² + b² − 2ab cos(θ + θ_0)),   x_θ = L_c(θ) − L_c(θ_min),
    J_A(θ) = a b sin(θ + θ_0) / L_c,          V_1(x_θ) = V_10 + A_1 x_θ              (6)
    F_θ = P_θ A_1 − P_T A_2                                                            (3)
    T_x = D_m P_x,  P_x = P_m1 − P_m2                                                  (4)
    F_a = [J_A(θ) F_θ, T_x / r_m]                                                      (2)

The stroke origin is the retracted length at the lower pitch stop, so x_θ ≥ 0 over the travel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .config import ArmParams, CylinderParams, MotorParams


@dataclass(frozen=True)
class Cylinder:
    """Pitch cylinder geometry and force."""

    params: CylinderParams
    theta_ref: float  # pitch at which the stroke is zero (the lower hard stop) [rad]

    @classmethod
    def from_config(cls, cyl: CylinderParams, arm: ArmParams) -> Cylinder:
        """Cylinder whose stroke is zero at the lower pitch stop."""
        return cls(cyl, arm.theta_min)

    def length(self, theta: float) -> float:
        """Pin-to-pin length L_c(θ) [m]."""
        c = self.params
        return math.sqrt(c.a * c.a + c.b * c.b - 2.0 * c.a * c.b * math.cos(theta + c.theta_0))

    def geometry(self, theta: float) -> tuple[float, float, float]:
        """(x_θ [m], J_A [m/rad], V_1 [m³]) at pitch θ."""
        c = self.params
        L = self.length(theta)
        x_th = L - self._L_ref
        J_A = c.a * c.b * math.sin(theta + c.theta_0) / L
        return x_th, J_A, c.V_10 + c.A_1 * x_th

    @cached_property
    def _L_ref(self) -> float:
        """L_c at the stroke origin [m] (computed once)."""
        return self.length(self.theta_ref)

    def J_A(self, theta: float) -> float:
        """J_A(θ) = dx_θ/dθ [m/rad]."""
        return self.geometry(theta)[1]

    def volume(self, theta: float) -> float:
        """Cap-side volume V_1(x_θ(θ)) [m³], eq. (6)."""
        return self.geometry(theta)[2]

    def force(self, P_theta: float) -> float:
        """Cylinder force F_θ = P_θ A_1 − P_T A_2 [N], eq. (3)."""
        return P_theta * self.params.A_1 - self.params.P_T * self.params.A_2

    def pressure_for_torque(self, T: float, theta: float) -> float:
        """Cap pressure giving pitch torque T: (1/A_1)(P_T A_2 + T/J_A), eq. (27) [Pa]."""
        c = self.params
        return (c.P_T * c.A_2 + T / self.J_A(theta)) / c.A_1


@dataclass(frozen=True)
class Motor:
    """Reach motor and pulley."""

    params: MotorParams

    def force(self, P_x: float) -> float:
        """Reach force F_x = D_m P_x / r_m [N], eqs. (2), (4)."""
        return self.params.D_m * P_x / self.params.r_m

    def pressure_for_force(self, F: float) -> float:
        """Differential pressure giving reach force F: (r_m / D_m) F, eq. (28) [Pa]."""
        return self.params.r_m * F / self.params.D_m

    @property
    def flow_per_speed(self) -> float:
        """D_m / r_m [m³/m]: motor flow per unit reach speed."""
        return self.params.D_m / self.params.r_m


@dataclass(frozen=True)
class Actuators:
    """Both actuators together: F_a from the measured pressures, eq. (2)."""

    cylinder: Cylinder
    motor: Motor

    @classmethod
    def from_config(cls, cyl: CylinderParams, motor: MotorParams, arm: ArmParams) -> Actuators:
        """Build from the rig configuration."""
        return cls(Cylinder.from_config(cyl, arm), Motor(motor))

    def force_f(self, theta: float, P_theta: float, P_m1: float, P_m2: float) -> tuple[float, float]:
        """F_a = [J_A(θ) F_θ, D_m P_x / r_m] as floats [N·m, N]."""
        return (self.cylinder.J_A(theta) * self.cylinder.force(P_theta),
                self.motor.force(P_m1 - P_m2))

    def force(self, q: np.ndarray, P_theta: float, P_m1: float, P_m2: float) -> np.ndarray:
        """F_a, shape (2,) [N·m, N], eq. (2)."""
        return np.array(self.force_f(float(q[0]), P_theta, P_m1, P_m2))
