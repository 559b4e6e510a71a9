"""Scripted force profiles F(t): constant, step, sine, chirp and random multisine."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .config import ProfileParams


@dataclass(frozen=True)
class Profile:
    """A two-axis force profile.

    ``F(t) = offset + amplitude ⊙ shape(t)`` while ``t_start ≤ t < t_end``, zero outside.
    ``sine``: sin(2π f t' + φ); ``chirp``: linear sweep f0 → f1 over the window (or 20 s when
    the window is open-ended); ``multisine``: ``components`` log-spaced sines in [f0, f1] with
    seeded random phases, scaled by 1/√components; ``step``: 1; ``constant``: 0 (offset only).
    t' = t − t_start. A cosine ramp of length ``ramp`` softens the onset.
    """

    params: ProfileParams
    _freqs: tuple[float, ...] = field(default=(), repr=False)
    _phases: tuple[tuple[float, float], ...] = field(default=(), repr=False)

    @classmethod
    def from_params(cls, p: ProfileParams) -> Profile:
        """Precompute multisine frequencies and phases."""
        if p.kind != "multisine":
            return cls(p)
        rng = np.random.default_rng(p.seed)
        lo, hi = max(p.f0, 1e-3), max(p.f1, max(p.f0, 1e-3))
        freqs = tuple(float(f) for f in np.geomspace(lo, hi, p.components))
        phases = tuple((float(a), float(b)) for a, b in rng.uniform(0, 2 * math.pi, (p.components, 2)))
        return cls(p, freqs, phases)

    @property
    def frame(self) -> str:
        """``"tip"`` or ``"joint"``."""
        return self.params.frame

    def __call__(self, t: float) -> tuple[float, float]:
        """Force [N] (or [N·m, N] in the joint frame) at time t [s]."""
        p = self.params
        if p.kind == "none" or t < p.t_start or t >= p.t_end:
            return (0.0, 0.0)
        tt = t - p.t_start
        ramp = 1.0
        if p.ramp > 0.0 and tt < p.ramp:
            ramp = 0.5 - 0.5 * math.cos(math.pi * tt / p.ramp)
        (a1, a2), (o1, o2), (ph1, ph2) = p.amplitude, p.offset, p.phase
        if p.kind == "constant":
            return (o1, o2)
        if p.kind == "step":
            return (o1 + a1, o2 + a2)
        if p.kind == "sine":
            w = 2 * math.pi * p.frequency
            return (o1 + ramp * a1 * math.sin(w * tt + ph1), o2 + ramp * a2 * math.sin(w * tt + ph2))
        if p.kind == "chirp":
            T = (p.t_end - p.t_start) if p.t_end < 1e8 else 20.0
            k = (p.f1 - p.f0) / T
            arg = 2 * math.pi * (p.f0 * tt + 0.5 * k * tt * tt)
            return (o1 + ramp * a1 * math.sin(arg + ph1), o2 + ramp * a2 * math.sin(arg + ph2))
        # multisine
        s1 = s2 = 0.0
        for f, (q1, q2) in zip(self._freqs, self._phases, strict=True):
            w = 2 * math.pi * f * tt
            s1 += math.sin(w + q1)
            s2 += math.sin(w + q2)
        scale = ramp / math.sqrt(len(self._freqs))
        return (o1 + a1 * scale * s1, o2 + a2 * scale * s2)
