"""Sensors: joint encoders and velocities, four pressures, the handle force sensor.

Each channel gets seeded Gaussian noise of the configured RMS, then quantization to the
configured step (round to nearest). RMS 0 and step 0 give exact values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import SensorParams


@dataclass(frozen=True)
class Measurement:
    """One sample of every sensor.

    Attributes
    ----------
    t : float
        Sample time [s].
    q, qd : tuple of 2 floats
        [θ rad, x m] and [θ̇ rad/s, ẋ m/s].
    pressures : tuple of 4 floats
        Gauge pressures [Pa]: pitch cap P_θ, pitch rod side, motor side 1 P_m1, side 2 P_m2.
    F_handle : tuple of 2 floats
        Force of the person on the handle in tip coordinates (X, Y) [N].

    """

    t: float
    q: tuple[float, float]
    qd: tuple[float, float]
    pressures: tuple[float, float, float, float]
    F_handle: tuple[float, float]


PRESSURE_NAMES = ("pitch_cap", "pitch_rod", "reach_motor_a", "reach_motor_b")


_EXACT_INT = 2.0**52  # below this |v/step| Python's round() is exact and ties go to even


def _quant(v: float, step: float) -> float:
    """V rounded to a multiple of step (half to even, as ``np.round``); plain floats."""
    if step > 0.0:
        x = v / step
        if -_EXACT_INT < x < _EXACT_INT:
            return round(x) * step
        return float(np.round(x) * step)  # huge or non-finite: numpy's rules
    return v


@dataclass
class Sensors:
    """Noisy, quantized sensor suite with its own seeded generator."""

    params: SensorParams
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def measure(self, exact: Measurement) -> Measurement:
        """Apply noise and quantization to an exact measurement."""
        p = self.params
        r = self._rng.standard_normal(10).tolist()

        def ch(v: float, rms: float, step: float, k: int) -> float:
            return _quant(v + rms * r[k] if rms > 0.0 else v, step)

        q = (ch(exact.q[0], p.noise_theta, p.quant_theta, 0), ch(exact.q[1], p.noise_x, p.quant_x, 1))
        qd = (ch(exact.qd[0], p.noise_theta_dot, 0.0, 2), ch(exact.qd[1], p.noise_x_dot, 0.0, 3))
        P = tuple(ch(exact.pressures[i], p.noise_pressure, p.quant_pressure, 4 + i) for i in range(4))
        F = (ch(exact.F_handle[0], p.noise_force, p.quant_force, 8),
             ch(exact.F_handle[1], p.noise_force, p.quant_force, 9))
        return Measurement(exact.t, q, qd, P, F)  # type: ignore[arg-type]
