"""Device-lag compensation: a bounded inverse of the flow devices' known dynamics.

The paper leaves "achieving the commanded flow" (25)-(26) to the devices' own control. The
devices are not ideal: the hydraulic transformer is a first-order lag τ, the servo valve a
second-order spool (ω_n, ζ), see :mod:`hpa_core.devices`. Their phase lag at the shape
mode of the virtual-coordination loop (tens of Hz) injects negative damping into V_E; with
the reference rig (τ = 15 ms, 100 Hz valve, M_v = diag(3, 6)) the loop is unstable without
compensation (docs/design.md, tests/core/test_lag_compensation.py).

The compensator multiplies each flow command by a lead that inverts the device model up to
a bounded high-frequency gain N:

    transformer:  C_θ(s) = (1 + τ s) / (1 + τ s / N)
    valve:        C_x(s) = (1 + 2ζ s/ω_n + s²/ω_n²) / (1 + 2ζ s/(N_2 ω_n) + s²/(N_2 ω_n)²)

with N_2 = √N_x, so that each lead has the continuous-time high-frequency gain N (N_θ for
the transformer, N_x for the valve). C(0) = 1: at steady state the commanded flow is the
flow of (25)-(26). The discrete form is the backward-Euler (s → (1 − z⁻¹)/dt) mapping of
each transfer function: stable for any N and dt, and its gain at the Nyquist frequency is
below N (1 kHz sampling, 100 Hz valve, N_x = 32: 7.4; 15 ms transformer, N_θ = 8: 6.5).
The device parameters come from the controller's model of the rig.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class RationalFilter:
    """Backward-Euler discretisation of (b_0 + b_1 s + b_2 s²) / (a_0 + a_1 s + a_2 s²).

    Parameters
    ----------
    num, den : tuple of 3 floats
        Coefficients of s⁰, s¹, s² of the numerator and denominator (den[0] > 0).
    dt : float
        Sample period [s].

    """

    num: tuple[float, float, float]
    den: tuple[float, float, float]
    dt: float
    _b: tuple[float, float, float] = field(init=False, repr=False)
    _a: tuple[float, float, float] = field(init=False, repr=False)
    _u: list[float] = field(init=False, repr=False)
    _y: list[float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        h = self.dt
        if not h > 0.0:
            raise ValueError(f"dt must be > 0, got {h}")

        def poly(c: tuple[float, float, float]) -> tuple[float, float, float]:
            # c0 + c1 (1 - z^-1)/h + c2 (1 - z^-1)^2/h^2, coefficients of z^0, z^-1, z^-2
            c0, c1, c2 = c
            return (c0 + c1 / h + c2 / h ** 2, -c1 / h - 2.0 * c2 / h ** 2, c2 / h ** 2)

        b, a = poly(self.num), poly(self.den)
        self._b = (b[0] / a[0], b[1] / a[0], b[2] / a[0])
        self._a = (1.0, a[1] / a[0], a[2] / a[0])
        self.reset()

    def reset(self, u0: float | None = None) -> None:
        """Forget the history; with ``u0`` start at the steady state y = u = u0 (DC gain 1)."""
        v = 0.0 if u0 is None else u0
        self._u = [v, v]
        self._y = [v, v]

    def step(self, u: float) -> float:
        """Filter one sample."""
        b, a = self._b, self._a
        y = b[0] * u + b[1] * self._u[0] + b[2] * self._u[1] - a[1] * self._y[0] - a[2] * self._y[1]
        self._u = [u, self._u[0]]
        self._y = [y, self._y[0]]
        return y

    def gain(self, f: float) -> complex:
        """Frequency response of the discrete filter at ``f`` [Hz] (for tests and docs)."""
        z1 = complex(math.cos(2 * math.pi * f * self.dt), -math.sin(2 * math.pi * f * self.dt))
        b, a = self._b, self._a
        return (b[0] + b[1] * z1 + b[2] * z1 * z1) / (a[0] + a[1] * z1 + a[2] * z1 * z1)


def transformer_lead(tau: float, max_gain: float, dt: float) -> RationalFilter:
    """(1 + τ s)/(1 + τ s/N): inverse of the transformer's first-order lag, HF gain N."""
    return RationalFilter((1.0, tau, 0.0), (1.0, tau / max_gain, 0.0), dt)


def valve_lead(omega_n: float, zeta: float, max_gain: float, dt: float) -> RationalFilter:
    """Inverse of the spool's second-order model with the poles moved to √N ω_n (HF gain N)."""
    w = omega_n
    wf = math.sqrt(max_gain) * w
    return RationalFilter((1.0, 2.0 * zeta / w, 1.0 / w ** 2),
                          (1.0, 2.0 * zeta / wf, 1.0 / wf ** 2), dt)


class DeviceLagCompensator:
    """Lead on both flow commands, built from the controller's rig model.

    Parameters
    ----------
    tau : float
        Transformer time constant of the model [s].
    omega_n, zeta : float
        Valve spool natural frequency [rad/s] and damping ratio of the model.
    max_gain_theta, max_gain_x : float
        High-frequency gain bound N of the transformer and the valve lead (≥ 1; 1: no lead).
    dt : float
        Sample period [s].

    """

    def __init__(self, tau: float, omega_n: float, zeta: float, max_gain_theta: float,
                 max_gain_x: float, dt: float):
        self.theta = transformer_lead(tau, max_gain_theta, dt)
        self.x = valve_lead(omega_n, zeta, max_gain_x, dt)
        self._init = False

    def reset(self) -> None:
        """Forget the history; the next command starts at steady state."""
        self._init = False

    def step(self, Q_theta: float, Q_x: float) -> tuple[float, float]:
        """Compensated flow commands [m³/s] for the desired delivered flows."""
        if not self._init:
            self.theta.reset(Q_theta)
            self.x.reset(Q_x)
            self._init = True
        return self.theta.step(Q_theta), self.x.step(Q_x)
