"""Polar pitch-reach arm: inertia, Coriolis, gravity, tip kinematics (equations.md §1, eq. (1)).

q = [θ, x]: pitch angle [rad] and reach [m]. Generalized forces are [N·m, N].
The hot path (plant integrator, controller) uses the float-tuple functions ``*_f``; the public
API returns numpy arrays.

    M_p = [[I_0 + m_x x², 0], [0, m_x + J_m / r_m²]]
    C_p = [[m_x x ẋ, m_x x θ̇], [−m_x x θ̇, 0]]
    G_p = [(m_0 g l_0 + m_x g x) cos θ,  m_x g sin θ]ᵀ,   V_G = (m_0 l_0 + m_x x) g sin θ
    tip: X = x cos θ,  Y = x sin θ

A payload carried at the tip is a rigid body fixed to the reach carriage: a point mass m_p at
the tip (distance x from the pivot) and an optional inertia I_p about its own centre, turning
with the pitch. Its kinetic energy ½ m_p (x² θ̇² + ẋ²) + ½ I_p θ̇² adds m_p x² + I_p to M₁₁ and
m_p to M₂₂, so every m_x above becomes m_x + m_p (C_p and G_p included) and I_0 becomes
I_0 + I_p. The plant carries its scenario's payload this way; the controller's model has none
(the payload is the unknown load that F̂_E1 adapts to).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import ArmParams, MotorParams

Vec2 = tuple[float, float]
Mat2 = tuple[float, float, float, float]  # row-major


@dataclass(frozen=True)
class Arm:
    """Rigid-body model of the arm.

    Parameters
    ----------
    arm : ArmParams
        Inertias, masses, gravity and travel.
    motor : MotorParams
        For the reflected motor inertia J_m / r_m².
    payload_mass : float
        Point mass m_p of a payload rigidly held at the tip [kg] (0: none, the controller's
        model). Adds its weight, inertia, Coriolis and centrifugal terms.
    payload_inertia : float
        The payload's own moment of inertia I_p about its centre [kg·m²] (it turns with θ).

    """

    arm: ArmParams
    motor: MotorParams
    payload_mass: float = 0.0
    payload_inertia: float = 0.0

    # --- float hot path -------------------------------------------------------------------
    @property
    def m_reach(self) -> float:
        """Effective reach inertia m_x + J_m / r_m² [kg]."""
        return self.arm.m_x + self.payload_mass + self.arm.J_m / self.motor.r_m**2

    def M_f(self, theta: float, x: float) -> Mat2:
        """M_p(q) as a row-major float tuple."""
        mx = self.arm.m_x + self.payload_mass
        return (self.arm.I_0 + mx * x * x + self.payload_inertia, 0.0, 0.0, self.m_reach)

    def C_f(self, theta: float, x: float, theta_d: float, x_d: float) -> Mat2:
        """C_p(q, q̇) as a row-major float tuple (Christoffel form, Ṁ − 2C skew)."""
        mx = self.arm.m_x + self.payload_mass
        return (mx * x * x_d, mx * x * theta_d, -mx * x * theta_d, 0.0)

    def Mdot_f(self, theta: float, x: float, theta_d: float, x_d: float) -> Mat2:
        """dM_p/dt along the motion."""
        mx = self.arm.m_x + self.payload_mass
        return (2.0 * mx * x * x_d, 0.0, 0.0, 0.0)

    def G_f(self, theta: float, x: float) -> Vec2:
        """G_p(q) = ∂V_G/∂q [N·m, N]."""
        a, g = self.arm, self.arm.g
        mx = a.m_x + self.payload_mass
        return ((a.m0_l0 + mx * x) * g * math.cos(theta), mx * g * math.sin(theta))

    def V_G_f(self, theta: float, x: float) -> float:
        """Gravitational potential V_G(q) [J], zero at θ = 0."""
        a = self.arm
        return (a.m0_l0 + (a.m_x + self.payload_mass) * x) * a.g * math.sin(theta)

    @staticmethod
    def tip_f(theta: float, x: float) -> Vec2:
        """Tip position (X, Y) [m] in the vertical plane."""
        return (x * math.cos(theta), x * math.sin(theta))

    @staticmethod
    def J_tip_f(theta: float, x: float) -> Mat2:
        """Tip Jacobian ∂(X, Y)/∂(θ, x), row-major."""
        c, s = math.cos(theta), math.sin(theta)
        return (-x * s, c, x * c, s)

    @staticmethod
    def q_from_tip_f(X: float, Y: float) -> Vec2:
        """Inverse kinematics: (θ, x) of the tip point (X, Y)."""
        return (math.atan2(Y, X), math.hypot(X, Y))

    # --- numpy API --------------------------------------------------------------------------
    def M(self, q: np.ndarray) -> np.ndarray:
        """M_p(q), shape (2, 2) [kg·m², kg]."""
        return np.reshape(self.M_f(float(q[0]), float(q[1])), (2, 2))

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C_p(q, q̇), shape (2, 2)."""
        return np.reshape(self.C_f(float(q[0]), float(q[1]), float(qd[0]), float(qd[1])), (2, 2))

    def G(self, q: np.ndarray) -> np.ndarray:
        """G_p(q), shape (2,) [N·m, N]."""
        return np.array(self.G_f(float(q[0]), float(q[1])))

    def V_G(self, q: np.ndarray) -> float:
        """Gravitational potential [J]."""
        return self.V_G_f(float(q[0]), float(q[1]))

    def tip(self, q: np.ndarray) -> np.ndarray:
        """Tip position [X, Y] [m], shape (2,)."""
        return np.array(self.tip_f(float(q[0]), float(q[1])))

    def J_tip(self, q: np.ndarray) -> np.ndarray:
        """Tip Jacobian, shape (2, 2)."""
        return np.reshape(self.J_tip_f(float(q[0]), float(q[1])), (2, 2))

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """½ q̇ᵀ M_p q̇ [J]."""
        m11, _, _, m22 = self.M_f(float(q[0]), float(q[1]))
        return 0.5 * (m11 * qd[0] ** 2 + m22 * qd[1] ** 2)


# ------------------------------------------------------------------ 2×2 float helpers ----
def inv2(m: Mat2) -> Mat2:
    """Inverse of a row-major 2×2 matrix."""
    a, b, c, d = m
    det = a * d - b * c
    return (d / det, -b / det, -c / det, a / det)


def mul2(m: Mat2, n: Mat2) -> Mat2:
    """Matrix product m n."""
    a, b, c, d = m
    e, f, g, h = n
    return (a * e + b * g, a * f + b * h, c * e + d * g, c * f + d * h)


def add2(m: Mat2, n: Mat2) -> Mat2:
    """Sum of two matrices, m + n."""
    return (m[0] + n[0], m[1] + n[1], m[2] + n[2], m[3] + n[3])


def T2(m: Mat2) -> Mat2:
    """Transpose."""
    return (m[0], m[2], m[1], m[3])


def mv2(m: Mat2, v: Vec2) -> Vec2:
    """Matrix-vector product m v."""
    return (m[0] * v[0] + m[1] * v[1], m[2] * v[0] + m[3] * v[1])


def quad2(m: Mat2, v: Vec2) -> float:
    """Quadratic form vᵀ m v."""
    return v[0] * (m[0] * v[0] + m[1] * v[1]) + v[1] * (m[2] * v[0] + m[3] * v[1])


def mtv2(m: Mat2, v: Vec2) -> Vec2:
    """mᵀ v."""
    return (m[0] * v[0] + m[2] * v[1], m[1] * v[0] + m[3] * v[1])
