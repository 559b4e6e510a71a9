"""Pressure lead: the measured pressures extrapolated over the loop delay (project addition).

With a loop delay the pressure loop of (25)-(26) and the actuator force F_a of (2)-(4) work on
pressures d seconds old while the flow they command acts now. On the reference tuning that,
not the delayed positions or the delayed handle force, is what breaks (57) under delay
(docs/theory.md §6.2, measured: two samples of delay on the pressures alone return 45-56 J;
on q, q̇ and F_handle alone, 0 J). The lead extrapolates each pressure with its rate over the
last sample period:

    P_lead,k = P_k + τ (P_k − P_{k−1}) / (t_k − t_{k−1}),        τ = ``pressure_lead``

a first-order prediction of P(t_k + τ). τ is a time: the transport delay plus half a sample
(the hold), e.g. 1.5 ms for one sample at 1 kHz. ``pressure_lead`` 0 returns the measured
pressures unchanged (the controller is then bit-identical to one without it). After a reset
or a gap of more than ``MAX_GAP`` sample periods the rate starts afresh (the first sample is
used as measured).
"""

from __future__ import annotations

__all__ = ["PressureLead", "MAX_GAP"]

#: sample periods between two samples beyond which their difference is no rate (a restart)
MAX_GAP = 5.0


class PressureLead:
    """First-order extrapolation of the four measured pressures by ``tau`` seconds.

    Parameters
    ----------
    tau : float
        Lead time τ [s] (≥ 0; 0: pass-through).
    dt : float
        Nominal sample period [s].

    """

    def __init__(self, tau: float, dt: float) -> None:
        self.tau, self.dt = float(tau), float(dt)
        self.reset()

    def reset(self) -> None:
        """Forget the previous sample: the next one is used as measured."""
        self._t: float | None = None
        self._P: tuple[float, ...] = ()

    def __call__(self, t: float, P: tuple[float, float, float, float]
                 ) -> tuple[float, float, float, float]:
        """The pressures at ``t + tau`` [Pa] from the sample (``t`` [s], ``P`` [Pa])."""
        if self.tau <= 0.0:
            return P
        t0, P0 = self._t, self._P
        self._t, self._P = t, P
        h = 0.0 if t0 is None else t - t0
        if not 0.0 < h <= MAX_GAP * self.dt:
            return P
        g = self.tau / h
        return (P[0] + g * (P[0] - P0[0]), P[1] + g * (P[1] - P0[1]),
                P[2] + g * (P[2] - P0[2]), P[3] + g * (P[3] - P0[3]))
