"""The checker's robust statistics and its report (no ROS)."""

from __future__ import annotations

import argparse
import json
import math
import random

import numpy as np
import pytest
from hpa_driver_check.report import FAIL, PASS, SKIP, Result, document, exit_code, table
from hpa_driver_check.tolerances import Tolerances, add_options, from_options

from hpa_driver_check import stats


def test_percentile_matches_numpy():
    rnd = random.Random(3)
    xs = [rnd.gauss(0, 1) for _ in range(101)]
    for p in (0, 5, 50, 90, 95, 100):
        assert stats.percentile(xs, p) == pytest.approx(float(np.percentile(xs, p)))
    assert math.isnan(stats.median([]))
    with pytest.raises(ValueError):
        stats.percentile(xs, 101)


def grid(n, period_ns=1_000_000):
    return [k * period_ns for k in range(n)]


def test_rate_and_jitter_ignore_a_stall_but_not_half_the_rate():
    s = grid(2000)
    stalled = s[:1000] + [t + 60_000_000 for t in s[1000:]]  # one 60 ms stall
    assert stats.median_rate(stalled) == pytest.approx(1000.0)
    assert stats.jitter(stalled, 1e-3, 95) == pytest.approx(0.0, abs=1e-12)
    assert stats.delivered_fraction(stalled, 1000.0) == pytest.approx(2000 / 2061, rel=1e-3)
    assert stats.median_rate(grid(1000, 2_000_000)) == pytest.approx(500.0)


def test_non_increasing_and_matched_fraction():
    assert stats.non_increasing([1, 2, 2, 3, 1]) == 2
    a, b = grid(100), grid(100)
    c = [t for i, t in enumerate(grid(100)) if i % 10]  # every 10th sample missing
    assert stats.matched_fraction(a, b, b) == 1.0
    assert stats.matched_fraction(a, b, c) == pytest.approx(0.9, abs=0.01)
    # a stream that started later is not held against the others
    assert stats.matched_fraction(a, a[20:], a) == 1.0


def test_stop_time_of_an_abrupt_stop_a_ringing_one_and_a_sag():
    dt, v = 1e-3, 0.05
    t = [k * dt for k in range(1000)]
    T = 0.4  # the joint stops at T
    q = [v * min(x, T) for x in t]
    assert stats.stop_time(t, q, 0.01, 0.1, 0.3, v) == pytest.approx(T, abs=2e-3)
    # ringing at 25 Hz (velocity amplitude 0.04, decaying in 0.05 s) about the rest position
    ring = [qq + (0.04 / (2 * math.pi * 25)) * math.sin(2 * math.pi * 25 * (x - T))
            * math.exp(-(x - T) / 0.05) * (x > T) for qq, x in zip(q, t, strict=True)]
    assert stats.stop_time(t, ring, 0.01, 0.1, 0.3, v) < T + 0.06
    # a sag at 0.003 (below the 0.01 threshold) does not count as moving
    sag = [qq + 0.003 * x for qq, x in zip(q, t, strict=True)]
    assert stats.stop_time(t, sag, 0.01, 0.1, 0.3, v) == pytest.approx(T, abs=0.02)
    # never stops: the stop is at the end of what was seen
    assert stats.stop_time(t, [v * x for x in t], 0.01, 0.1, 0.3, v) > 0.85
    assert stats.stop_time(t, q, 0.01, 0.1, 2.0, v) is None  # nothing after t_from


def test_table_and_json_list_every_result():
    res = [Result.verdict("rate", True, "1000 Hz", "1000 Hz ± 2 %", rate_hz=1000.0),
           Result.verdict("watchdog", False, "pitch 0.9 s", "≤ 0.2 s", "still moving",
                          stop=float("nan")),
           Result.skip("lifecycle", "no lifecycle services")]
    text = table(res)
    assert "rate" in text and "FAIL" in text and "no lifecycle services" in text
    assert text.splitlines()[-1] == "1 passed, 1 failed, 1 skipped"
    assert exit_code(res) == 1 and exit_code(res[:1]) == 0 and exit_code(res[2:]) == 0
    doc = json.loads(document(res, node="/hpa/plant", config={}, tolerances={}, duration=1.0))
    assert doc["results"] == {"rate": PASS, "watchdog": FAIL, "lifecycle": SKIP}
    assert doc["exit_code"] == 1 and doc["checks"][1]["values"]["stop"] is None  # NaN -> null


def test_every_tolerance_is_an_option_with_units():
    p = argparse.ArgumentParser()
    add_options(p)
    helps = {a.dest: a.help for a in p._actions if a.dest.startswith("tol_")}
    assert len(helps) == len(Tolerances.__dataclass_fields__)
    assert all("[" in h and "default" in h for h in helps.values())
    tol = from_options(p.parse_args(["--jitter-limit", "0.004", "--watchdog-margin", "0.3"]))
    assert tol.jitter_limit == 0.004 and tol.watchdog_margin == 0.3
    with pytest.raises(ValueError, match="--rate-tolerance"):
        from_options(p.parse_args(["--rate-tolerance", "-1"]))
    with pytest.raises(ValueError, match="gravity"):
        from_options(p.parse_args(["--gravity-min", "3"]))
    assert Tolerances().pressure_margin_for(5e3) == 5e4
