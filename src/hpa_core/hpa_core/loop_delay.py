"""The loop delay as real time sees it: a per-sample command age, seeded or measured.

``scenario.sim.sensor_delay`` is a fixed delay in samples (the rig's FIFO). On top of it a run
can have an *age sequence* a_k ≥ 0 [samples]: at sample k the controller gets the sensor sample
of k − a_k (stamped t_k), as a real-time suite does when a message arrives late, is lost, or
a burst of scheduling stalls holds several back. The sequence is

- **seeded** (:func:`seeded_ages`): each sample is one sample late with probability
  ``delay_jitter``, lost with probability ``delay_drop`` (the controller answers the previous
  sample again, its age grows by one), and with probability ``delay_burst`` a burst starts in
  which ``delay_burst_length`` samples are ``delay_burst_extra`` samples late;
- **measured** (:func:`ages_from_file`): the command ages of a real-time run [s], one a line
  (``#`` comments), rounded to samples and repeated when the run is longer.

Delivery is in order: the delivered sample index never goes back (a late sample is never
answered after a newer one), as the controller's input gate enforces online.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .pressure_lead import matched_lead

__all__ = ["seeded_ages", "ages_from_file", "delivered_index", "has_age_model", "AgedReader",
           "expected_delay", "answer_delay", "effective_lead", "expected_lead",
           "margin_warning", "AgeMeter"]


def has_age_model(sim) -> bool:
    """True when ``scenario.sim`` asks for a seeded age sequence."""
    return sim.delay_jitter > 0.0 or sim.delay_drop > 0.0 or sim.delay_burst > 0.0


def seeded_ages(n: int, sim) -> np.ndarray:
    """The seeded age sequence a_k [samples] of ``n`` samples (module docstring)."""
    rng = np.random.default_rng(sim.delay_seed)
    u = rng.random((n, 3))
    ages = np.zeros(n, dtype=np.int64)
    burst_left = 0
    for k in range(n):
        a = 1 if u[k, 0] < sim.delay_jitter else 0
        if burst_left == 0 and u[k, 2] < sim.delay_burst:
            burst_left = sim.delay_burst_length
        if burst_left > 0:
            a += sim.delay_burst_extra
            burst_left -= 1
        if u[k, 1] < sim.delay_drop and k > 0:
            a = max(a, int(ages[k - 1]) + 1)  # lost: the previous sample again
        ages[k] = a
    return ages


def ages_from_file(path: str | Path, dt: float, n: int) -> np.ndarray:
    """Measured command ages [s] of a file, as samples (rounded), ``n`` of them (cycled).

    Raises
    ------
    ValueError
        No age in the file, or a negative or non-finite one (the line is named).

    """
    vals = []
    for i, line in enumerate(Path(path).read_text().splitlines(), 1):
        text = line.split("#", 1)[0].strip().rstrip(",")
        if not text:
            continue
        try:
            v = float(text.split(",")[-1])
        except ValueError:
            raise ValueError(f"{path}:{i}: not a command age in seconds: {line!r}") from None
        if not np.isfinite(v) or v < 0.0:
            raise ValueError(f"{path}:{i}: command age must be finite and >= 0 s, got {v}")
        vals.append(v)
    if not vals:
        raise ValueError(f"{path}: no command ages")
    a = np.rint(np.asarray(vals) / dt).astype(np.int64)
    return np.resize(a, n)


def delivered_index(ages: np.ndarray) -> np.ndarray:
    """Index of the sample delivered at each k: max over j ≤ k of (j − a_j), at least 0."""
    k = np.arange(len(ages))
    return np.maximum(np.maximum.accumulate(k - ages), 0)


class AgedReader:
    """Wraps a rig's :meth:`read`: the sample of k − a_k, stamped t_k.

    Parameters
    ----------
    read : callable
        The rig's read (already delayed by ``sensor_delay``).
    ages : ndarray of int
        a_k [samples].

    """

    def __init__(self, read, ages: np.ndarray) -> None:
        self._read = read
        self._idx = delivered_index(np.asarray(ages, dtype=np.int64))
        self._hist: list = []
        self.k = 0

    def read(self):
        """The aged sample of the current k (call once per sample)."""
        from .sensors import Measurement

        m = self._read()
        self._hist.append(m)
        k = self.k
        j = int(self._idx[k]) if k < len(self._idx) else k
        self.k += 1
        src = self._hist[j]
        if src is m:
            return m
        return Measurement(m.t, src.q, src.qd, src.pressures, src.F_handle)


def expected_delay(mode: str, rate: float) -> float:
    """Expected effective loop delay [s] of a timing mode at control rate ``rate`` [Hz].

    Lock-step: the plant waits for the answer, so only the hold's half sample (0.5/rate).
    Real time with separate processes: at least one sample more (1.5/rate): the command of
    sample k is applied from the next plant period (docs/robustness.md measures it).
    """
    return (0.5 if mode == "lockstep" else 1.5) / rate


def answer_delay(age: float, rate: float) -> float:
    """The loop delay [s] of an answer computed ``age`` [s] after its sample's stamp.

    Real time: the rig applies the answer from its first tick after it is computed, so the
    delay is the whole periods of the age plus one (at ``rate`` [Hz]); a negative age is 0.
    """
    return (math.floor(max(age, 0.0) * rate) + 1) / rate


def effective_lead(delay: float, rate: float) -> float:
    """The pressure lead [s] matching an effective loop delay ``delay`` [s] at ``rate`` [Hz].

    :func:`hpa_core.pressure_lead.matched_lead` of its transport part (the delay less the
    hold's half sample), so the delay less a quarter sample.
    """
    return matched_lead(delay - 0.5 / rate, rate)


def expected_lead(mode: str, rate: float) -> float:
    """The lead [s] of the mode's expected delay (:func:`expected_delay`, :func:`effective_lead`).

    1.25 periods in real time, a quarter in lock-step.
    """
    return effective_lead(expected_delay(mode, rate), rate)


def margin_warning(margin: float, delay: float, layer_on: bool, what: str = "expected",
                   rate: float = 0.0, lead: float = 0.0) -> str | None:
    """One line when ``delay`` [s] exceeds the tuning's ``margin`` [s].

    None when it does not, or when the margin is not measured (0). With the control ``rate``
    [Hz] and no pressure lead (``lead`` 0), the line also names the ``controller.pressure_lead``
    that matches the delay (:func:`effective_lead`: the delay less a quarter sample).
    """
    if not margin > 0.0 or delay <= margin:
        return None
    then = ("the passivity layer will have to act (amplification reduced while it does)"
            if layer_on else "(57) will fail: the machine can return energy to the person")
    hint = ""
    if rate > 0.0 and not lead > 0.0:
        hint = (f"; controller.pressure_lead:={effective_lead(delay, rate):.6g} leads the "
                "pressures over it")
    return (f"{what} effective loop delay {delay * 1e3:.2f} ms exceeds the tuning's delay margin "
            f"{margin * 1e3:.2f} ms (controller.delay_margin, python -m hpa_core.delay_margin): "
            f"{then}{hint}")


class AgeMeter:
    """Command ages [s] of the samples answered since the last :meth:`window`."""

    def __init__(self) -> None:
        self._a: list[float] = []
        self.total = 0

    def add(self, age: float) -> None:
        """One sample's age: the controller's clock at the answer minus the sample's stamp."""
        self._a.append(age)
        self.total += 1

    def window(self) -> tuple[int, float, float, float]:
        """(count, median, 95th percentile, max) [s] of the window; then a new window."""
        a, self._a = self._a, []
        if not a:
            return 0, float("nan"), float("nan"), float("nan")
        v = np.asarray(a)
        return len(a), float(np.median(v)), float(np.percentile(v, 95)), float(v.max())
