"""Pressure lead: the measured pressures extrapolated over the loop delay (project addition).

With a loop delay the pressure loop of (25)-(26) and the actuator force F_a of (2)-(4) work on
pressures d seconds old while the flow they command acts now. On the reference tuning that,
not the delayed positions or the delayed handle force, is what breaks (57) under delay
(docs/theory.md §6.2, measured: two samples of delay on the pressures alone return 45-56 J;
on q, q̇ and F_handle alone, 0 J). The lead extrapolates each pressure with its rate over the
last sample period:

    P_lead,k = P_k + τ (P_k − P_{k−1}) / (t_k − t_{k−1}),        τ = ``pressure_lead``

a first-order prediction of P(t_k + τ). τ is a time: the transport delay plus a quarter
sample (:func:`matched_lead`), e.g. 1.25 ms for one sample at 1 kHz. Measured on every delayed
case of docs/robustness.md ("The pressure lead"): the delay plus half a sample, the effective
delay of the hold, leads too far at 500 Hz. ``pressure_lead`` 0 returns the measured
pressures unchanged (the controller is then bit-identical to one without it). After a reset
or a gap of more than ``MAX_GAP`` sample periods the rate starts afresh (the first sample is
used as measured).
"""

from __future__ import annotations

__all__ = ["PressureLead", "MAX_GAP", "HOLD_SHARE", "matched_lead"]

#: sample periods between two samples beyond which their difference is no rate (a restart)
MAX_GAP = 5.0
#: the part of a sample period the matched lead adds to the transport delay (measured; see
#: the module docstring)
HOLD_SHARE = 0.25


def matched_lead(delay: float, rate: float) -> float:
    """The ``pressure_lead`` [s] that matches a transport delay ``delay`` [s] at ``rate`` [Hz].

    The delay plus :data:`HOLD_SHARE` of a sample period; 0 for a negative delay.
    """
    return delay + HOLD_SHARE / rate if delay >= 0.0 else 0.0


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

    def __call__(self, t: float, P: tuple[float, float, float, float],
                 extra: float = 0.0) -> tuple[float, float, float, float]:
        """The pressures at ``t + tau + extra`` [Pa] from the sample (``t`` [s], ``P`` [Pa]).

        ``extra`` [s]: this sample's own lead beyond ``tau`` (a measured delay); 0 by default.
        """
        t0, P0 = self._t, self._P
        self._t, self._P = t, P
        tau = self.tau + extra
        if tau <= 0.0:
            return P
        h = 0.0 if t0 is None else t - t0
        if not 0.0 < h <= MAX_GAP * self.dt:
            return P
        g = tau / h
        return (P[0] + g * (P[0] - P0[0]), P[1] + g * (P[1] - P0[1]),
                P[2] + g * (P[2] - P0[2]), P[3] + g * (P[3] - P0[3]))
