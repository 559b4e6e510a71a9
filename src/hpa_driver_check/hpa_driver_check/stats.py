"""Robust statistics of sampled signals (ROS-free, no numpy).

The checker runs on machines that stall now and then (this project's 2-core VM stalls
30-60 ms a few times a minute), so every timing figure is a median or a percentile, never a
maximum: one stall must not fail a driver, a driver that is wrong most of the time must.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["percentile", "median", "periods", "median_rate", "jitter", "delivered_fraction",
           "non_increasing", "matched_fraction", "moving_median", "window_median", "stop_time"]


def percentile(values: Sequence[float], p: float) -> float:
    """The ``p``-th percentile (0..100) by linear interpolation between order statistics.

    Same definition as ``numpy.percentile`` (method ``linear``). NaN for an empty sequence.
    """
    if not 0.0 <= p <= 100.0:
        raise ValueError(f"percentile {p} outside 0..100")
    xs = sorted(values)
    if not xs:
        return math.nan
    pos = (len(xs) - 1) * p / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def median(values: Sequence[float]) -> float:
    """The median (NaN for an empty sequence)."""
    return percentile(values, 50.0)


def periods(stamps_ns: Sequence[int]) -> list[float]:
    """Differences of consecutive stamps [s] (in the order received)."""
    return [(b - a) * 1e-9 for a, b in zip(stamps_ns, stamps_ns[1:], strict=False)]


def median_rate(stamps_ns: Sequence[int]) -> float:
    """Sample rate from the median stamp period [Hz] (NaN with fewer than two stamps).

    A stall (a few long periods, then the schedule resumes) leaves the median unchanged; a
    driver publishing at half the rate doubles it.
    """
    d = [p for p in periods(stamps_ns) if p > 0.0]
    m = median(d)
    return 1.0 / m if d and m > 0.0 else math.nan


def jitter(stamps_ns: Sequence[int], period: float, p: float = 95.0) -> float:
    """The ``p``-th percentile of |stamp period − ``period``| [s]."""
    return percentile([abs(d - period) for d in periods(stamps_ns)], p)


def delivered_fraction(stamps_ns: Sequence[int], rate: float) -> float:
    """Samples received / samples due at ``rate`` over the span of the stamps."""
    if len(stamps_ns) < 2:
        return 0.0
    span = (max(stamps_ns) - min(stamps_ns)) * 1e-9
    due = span * rate + 1.0
    return len(stamps_ns) / due if due > 0 else 0.0


def non_increasing(stamps_ns: Sequence[int]) -> int:
    """How many stamps are not strictly newer than the one before (in the order received)."""
    return sum(1 for a, b in zip(stamps_ns, stamps_ns[1:], strict=False) if b <= a)


def matched_fraction(*streams: Sequence[int]) -> float:
    """Fraction of the stamps in the common span of every stream that every stream carries.

    The span is [latest first stamp, earliest last stamp]: a stream that started or stopped
    a little earlier than the others is not counted against the driver.
    """
    if not streams or any(len(s) == 0 for s in streams):
        return 0.0
    lo = max(min(s) for s in streams)
    hi = min(max(s) for s in streams)
    sets = [{t for t in s if lo <= t <= hi} for s in streams]
    union = set().union(*sets)
    if not union:
        return 0.0
    common = set.intersection(*sets)
    return len(common) / len(union)


def moving_median(values: Sequence[float], n: int) -> list[float]:
    """Centred moving median over ``n`` samples (shorter at the ends)."""
    if n <= 1:
        return list(values)
    h = n // 2
    return [median(values[max(0, i - h):i + h + 1]) for i in range(len(values))]


def window_median(times: Sequence[float], values: Sequence[float], t0: float, t1: float
                  ) -> float:
    """Median of the values whose time is in [t0, t1] (NaN if none)."""
    return median([v for t, v in zip(times, values, strict=True) if t0 <= t <= t1])


def stop_time(times: Sequence[float], values: Sequence[float], threshold: float,
              window: float, t_from: float, speed_before: float) -> float | None:
    """When a joint stopped moving after ``t_from``, from its mean speed over ``window``.

    The mean speed over [t, t + window] (positions smoothed by a 5-sample median) averages
    out a decaying oscillation about the rest position (the open-loop hydraulics ring for
    ~0.1 s at 20-30 Hz) and ignores a slow sag below ``threshold``, but not a joint that
    keeps moving. With t* the last window start whose mean speed is at least ``threshold``,
    the joint stopped at ``t* + window · threshold/|speed_before|``: exact for a joint that
    stops abruptly from ``speed_before``. ``t_from`` itself when it was not moving after it,
    None when no sample came after ``t_from`` or the speed before is unknown.
    """
    n = len(times)
    if not any(t > t_from for t in times) or not speed_before or speed_before != speed_before:
        return None
    qs = moving_median(values, 5)
    last = None
    j = 0
    for i in range(n):
        if times[i] < t_from - window:
            continue
        j = max(j, i + 1)
        while j < n and times[j] < times[i] + window:
            j += 1
        if j >= n:
            break
        if abs(qs[j] - qs[i]) / (times[j] - times[i]) >= threshold:
            last = times[i]
    if last is None:
        return t_from
    return max(t_from, last + window * threshold / abs(speed_before))
