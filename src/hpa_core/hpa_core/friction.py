"""Friction of the actuators: smoothed Coulomb plus viscous, on the cylinder stroke and the motor shaft.

One model for the plant (the physics) and the controller's optional friction feed-forward
(its model of the physics)::

    v = J_A(θ) θ̇,   F_cyl = −(F_c tanh(v / v_s) + b_c v)            (cylinder stroke, N)
    ω = ẋ / r_m,    T_mot = −(T_c tanh(ω / ω_s) + b_m ω)            (motor shaft, N·m)
    generalized:    [J_A F_cyl,  T_mot / r_m]                         (N·m on θ, N on x)
"""

from __future__ import annotations

import math

from .config import FrictionParams


def friction_force(f: FrictionParams, r_m: float, J_A: float, theta_d: float, x_d: float
                   ) -> tuple[float, float]:
    """Generalized friction force [N·m, N] at the joint rates (opposes motion; 0 when disabled).

    Parameters
    ----------
    f : FrictionParams
        Friction coefficients.
    r_m : float
        Pulley radius [m].
    J_A : float
        Cylinder stroke per pitch angle at the current pose [m/rad].
    theta_d, x_d : float
        Pitch rate [rad/s] and reach rate [m/s].

    """
    if not f.enabled:
        return (0.0, 0.0)
    v = J_A * theta_d
    F_cyl = -(f.cyl_coulomb * math.tanh(v / f.v_smooth) + f.cyl_viscous * v)
    w = x_d / r_m
    T_mot = -(f.motor_coulomb * math.tanh(w / f.w_smooth) + f.motor_viscous * w)
    return (J_A * F_cyl, T_mot / r_m)


def coulomb_level(f: FrictionParams, r_m: float, J_A: float) -> tuple[float, float]:
    """Magnitude of the generalized Coulomb friction [N·m, N] (0 when disabled)."""
    if not f.enabled:
        return (0.0, 0.0)
    return (J_A * f.cyl_coulomb, f.motor_coulomb / r_m)
