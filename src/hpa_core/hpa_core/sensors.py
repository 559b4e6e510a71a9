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
        self._channels_of: SensorParams | None = None

    def _channels(self, p: SensorParams) -> tuple[tuple[float, float], ...]:
        """(noise RMS, quantization step) of the 10 channels, in :class:`Measurement` order."""
        if p is not self._channels_of:  # once per params object (rebuilt when they change)
            P = (p.noise_pressure, p.quant_pressure)
            F = (p.noise_force, p.quant_force)
            self._chan = ((p.noise_theta, p.quant_theta), (p.noise_x, p.quant_x),
                          (p.noise_theta_dot, 0.0), (p.noise_x_dot, 0.0), P, P, P, P, F, F)
            self._channels_of = p
        return self._chan

    def measure(self, exact: Measurement) -> Measurement:
        """Apply noise and quantization to an exact measurement."""
        r = self._rng.standard_normal(10).tolist()
        q, qd, P, F = exact.q, exact.qd, exact.pressures, exact.F_handle
        v = [_quant(x + rms * n if rms > 0.0 else x, step) for x, n, (rms, step) in
             zip((q[0], q[1], qd[0], qd[1], P[0], P[1], P[2], P[3], F[0], F[1]), r,
                 self._channels(self.params), strict=True)]
        return Measurement(exact.t, (v[0], v[1]), (v[2], v[3]), (v[4], v[5], v[6], v[7]),
                           (v[8], v[9]))
