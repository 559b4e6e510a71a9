"""Sensors: joint encoders and velocities, four pressures, the handle force sensor.

Each channel gets seeded Gaussian noise of the configured RMS, then quantization to the
configured step (round to nearest). RMS 0 and step 0 give exact values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import SensorParams
from .records import fast_init


@fast_init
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


_BLOCK = 256  # samples of noise drawn at once


@dataclass
class Sensors:
    """Noisy, quantized sensor suite with its own seeded generator."""

    params: SensorParams
    seed: int = 0

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._channels_of: SensorParams | None = None
        self._noise: list[float] = []
        self._next = 0

    def _draw(self) -> list[float]:
        """The next sample's 10 standard normal draws.

        Drawn ``_BLOCK`` samples at a time: the generator's stream is the same as one draw of
        10 per sample (tested), at a fraction of the per-call cost.
        """
        i = self._next
        if i >= len(self._noise):
            self._noise = self._rng.standard_normal(10 * _BLOCK).tolist()
            i = 0
        self._next = i + 10
        return self._noise[i:i + 10]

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
        """Apply noise and quantization to an exact measurement.

        Each channel: v + rms·n (n the channel's standard normal draw, when rms > 0), then
        rounded to a multiple of its step (half to even, as ``np.round``; when step > 0).
        """
        r = self._draw()
        q, qd, P, F = exact.q, exact.qd, exact.pressures, exact.F_handle
        v = []
        for x, n, (rms, step) in zip((q[0], q[1], qd[0], qd[1], P[0], P[1], P[2], P[3],
                                      F[0], F[1]), r, self._channels(self.params), strict=True):
            if rms > 0.0:
                x = x + rms * n
            if step > 0.0:
                y = x / step
                # plain floats: round() is exact below 2^52; huge or non-finite: numpy's rules
                x = round(y) * step if -_EXACT_INT < y < _EXACT_INT else float(np.round(y) * step)
            v.append(x)
        return Measurement(exact.t, (v[0], v[1]), (v[2], v[3]), (v[4], v[5], v[6], v[7]),
                           (v[8], v[9]))
