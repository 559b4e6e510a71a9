"""The checks: verdicts from what was gathered (ROS-free).

Every check reads a :class:`~hpa_driver_check.records.Gathered`, the rig's
:class:`~hpa_driver_check.expect.Expectation` and the :class:`Tolerances`, and returns one
:class:`~hpa_driver_check.report.Result` with the measured figure and its limit. A check
that lacks the data it needs (no valid sample, a phase that could not run) is SKIPped with
the reason, so a broken driver fails the check of its fault and not every check after it.

:data:`CHECKS` lists the ids in the order they run and report; :data:`PHASES` says which
phase of the run (:mod:`hpa_driver_check.runner`) each check needs.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence

from hpa_core.sensors import PRESSURE_NAMES
from hpa_core.wire import JOINT_NAMES

from .expect import Expectation
from .records import DiagRec, Gathered, JointRec, Move
from .report import Result
from .stats import (
    delivered_fraction,
    jitter,
    matched_fraction,
    median,
    median_rate,
    moving_median,
    non_increasing,
    percentile,
    stop_time,
    window_median,
)
from .tolerances import Tolerances

__all__ = ["CHECKS", "PHASES", "SENSOR_TYPES", "COMMAND_TYPE", "evaluate", "SPEED_WINDOW",
           "EDGE_WINDOW", "driver_errors"]

JOINT_STATE = "sensor_msgs/msg/JointState"
#: relative topic name -> the message type the contract requires
SENSOR_TYPES = {"joint_states": JOINT_STATE, "pressures": JOINT_STATE,
                "handle_wrench": "geometry_msgs/msg/WrenchStamped"}
COMMAND_TYPE = JOINT_STATE
#: samples of the moving median a joint speed is judged on
SPEED_WINDOW = 10
#: the window [s] a position is taken as the median of (start and end of a window)
EDGE_WINDOW = 0.1
#: a joint's mean speed over this window [s] tells whether it moves (averages the ringing)
STOP_WINDOW = 0.1
#: diagnostic_msgs/DiagnosticStatus.ERROR
ERROR_LEVEL = 2
JOINTS = JOINT_NAMES
UNITS = ("rad", "m")

#: check id -> what it checks (the order is the order of the report)
CHECKS: dict[str, str] = {
    "types": "message types, one reliable publisher (the driver) per sensor topic, the driver "
             "subscribes flow_command",
    "names": "joint and pressure names and value lengths of every message",
    "finite": "no NaN or infinite value in any message",
    "frame": "header.frame_id of joint_states and handle_wrench",
    "rate": "sample rate (median stamp period) and samples delivered vs loop.rate",
    "jitter": "95th percentile of the deviation of the stamp period from its median",
    "continuity": "samples keep coming while the driver is active (the longest gap)",
    "monotonic": "stamps strictly increase on every sensor topic",
    "same_stamp": "the three sensor messages of a sample carry the same stamp",
    "clock": "stamps are near the checker's ROS time (median sample age)",
    "pressure_range": "pressures inside [vapour floor, relief]",
    "gravity": "under zero flow the pitch actuator force (from the pressures, and the effort) "
               "holds the arm up: sign and size of the gravity torque",
    "zero_hold": "zero flow commanded: position drift and speed",
    "direction": "a small positive / negative flow moves each joint the positive / negative "
                 "way at about the speed the rig model gives",
    "watchdog": "commands stop: the arm stops within the driver's command timeout + a margin",
    "single_source": "a second flow_command publisher: zero flow and ERROR on /diagnostics",
    "lifecycle": "configure, activate, deactivate, cleanup reach their states",
    "inactive_hold": "while inactive a commanded flow moves nothing",
}
#: check id -> the run phase it needs
PHASES: dict[str, str] = {
    "types": "baseline", "names": "baseline", "finite": "baseline", "frame": "baseline",
    "rate": "baseline", "jitter": "baseline", "continuity": "baseline", "monotonic": "baseline",
    "same_stamp": "baseline", "clock": "baseline", "pressure_range": "baseline",
    "gravity": "baseline", "zero_hold": "baseline", "direction": "direction",
    "watchdog": "watchdog", "single_source": "source", "lifecycle": "lifecycle",
    "inactive_hold": "lifecycle",
}


# ------------------------------------------------------------------ helpers ----------------
def _valid(records: Sequence[JointRec]) -> list[JointRec]:
    return [r for r in records if r.problem is None and r.q is not None and r.qd is not None]


def _ms(x: float) -> str:
    return f"{x * 1e3:.2f} ms"


def _speeds(js: Sequence[JointRec], joint: int) -> tuple[list[float], list[float]]:
    """Times and the moving median of a joint's measured speed."""
    return [r.recv for r in js], moving_median([r.qd[joint] for r in js], SPEED_WINDOW)


def _position(js: Sequence[JointRec], joint: int, t0: float, t1: float) -> float:
    return window_median([r.recv for r in js], [r.q[joint] for r in js], t0, t1)


def _thresholds(tol: Tolerances) -> tuple[float, float]:
    """A joint counts as moving at or above these speeds [rad/s, m/s]."""
    return tol.stop_fraction * tol.test_speed_theta, tol.stop_fraction * tol.test_speed_x


def _no_samples(cid: str, what: str = "no valid joint_states sample") -> Result:
    return Result.skip(cid, f"{what} in the window (see names, finite)")


# ------------------------------------------------------------------ graph and content ------
def check_types(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Message types and publishers of the sensor topics; the driver's command subscription."""
    problems = []
    for topic, typ in SENSOR_TYPES.items():
        eps = g.publishers.get(topic, [])
        if not eps:
            problems.append(f"{topic}: no publisher")
            continue
        if len(eps) > 1:
            problems.append(f"{topic}: {len(eps)} publishers "
                            f"({', '.join(sorted(e.node for e in eps))})")
        for e in eps:
            if e.type != typ:
                problems.append(f"{topic}: {e.type} from {e.node}, expected {typ}")
            if not e.reliable:
                problems.append(f"{topic}: best-effort publisher {e.node}, expected reliable")
            if e.node != g.driver:
                problems.append(f"{topic}: published by {e.node}, not by the driver {g.driver}")
    subs = [e for e in g.command_subscribers if e.node == g.driver]
    if not subs:
        problems.append(f"flow_command: {g.driver} does not subscribe to it")
    for e in subs:
        if e.type != COMMAND_TYPE:
            problems.append(f"flow_command: {g.driver} subscribes with {e.type}")
    limit = ("JointState (joint_states, pressures), WrenchStamped (handle_wrench), reliable, "
             "one publisher: the driver; it subscribes flow_command (JointState)")
    measured = ("as required" if not problems else
                f"{len(problems)} problem{'s' if len(problems) > 1 else ''}")
    return Result.verdict("types", not problems, measured, limit, "; ".join(problems),
                          problems=problems)


def check_names(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Names and lengths of every joint_states and pressures message."""
    n = len(g.joints) + len(g.pressures)
    if n == 0:
        return Result.skip("names", "no sensor message received")
    bad = Counter()
    seen: dict[str, tuple[str, ...]] = {}
    for topic, recs in (("joint_states", g.joints), ("pressures", g.pressures)):
        for r in recs:
            if r.problem in ("names", "length"):
                bad[f"{topic} {r.problem}"] += 1
                if r.names and topic not in seen:
                    seen[topic] = r.names
    n_bad = sum(bad.values())
    detail = ", ".join(f"{k}: {v}" for k, v in sorted(bad.items()))
    if seen:
        detail += "; names seen: " + "; ".join(f"{t} {list(v)}" for t, v in seen.items())
    return Result.verdict(
        "names", n_bad == 0, f"{n_bad} of {n} messages wrong",
        f"0 (joint_states [pitch, reach] with position, velocity; pressures "
        f"[{', '.join(PRESSURE_NAMES)}])", detail, wrong=n_bad, messages=n)


def check_finite(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """No NaN or infinity in any sensor message."""
    recs = [*g.joints, *g.pressures, *g.wrenches]
    if not recs:
        return Result.skip("finite", "no sensor message received")
    n_bad = sum(r.problem == "non_finite" for r in recs)
    return Result.verdict("finite", n_bad == 0, f"{n_bad} of {len(recs)} messages", "0",
                          non_finite=n_bad, messages=len(recs))


def check_frame(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """``header.frame_id`` of joint_states and handle_wrench."""
    want = g.expected_frame
    frames = {"joint_states": Counter(r.frame for r in g.joints),
              "handle_wrench": Counter(r.frame for r in g.wrenches)}
    if not g.joints and not g.wrenches:
        return Result.skip("frame", "no sensor message received")
    wrong = {t: sum(v for f, v in c.items() if f != want) for t, c in frames.items()}
    shown = ", ".join(f"{t} {c.most_common(1)[0][0]!r}" for t, c in frames.items() if c)
    detail = "; ".join(f"{t}: {n} messages not in {want!r} ({dict(frames[t])})"
                       for t, n in wrong.items() if n)
    return Result.verdict("frame", not any(wrong.values()), shown, repr(want), detail,
                          wrong=wrong)


# ------------------------------------------------------------------ timing -----------------
def _baseline_stamps(g: Gathered) -> list[int]:
    return [r.stamp_ns for r in g.in_phase(g.joints, "baseline")]


def check_rate(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Rate from the median stamp period, and the fraction of samples delivered."""
    stamps = _baseline_stamps(g)
    limit = (f"{exp.control_rate:g} Hz ± {tol.rate_tolerance * 100:g} %, "
             f"≥ {tol.min_delivered * 100:g} % delivered")
    if len(stamps) < 10:
        return Result.skip("rate", f"{len(stamps)} samples in the baseline window", limit)
    rate = median_rate(stamps)
    delivered = delivered_fraction(stamps, exp.control_rate)
    rel = abs(rate - exp.control_rate) / exp.control_rate
    ok = rel <= tol.rate_tolerance and delivered >= tol.min_delivered
    return Result.verdict("rate", ok, f"{rate:.1f} Hz, {delivered * 100:.1f} % delivered",
                          limit, rate_hz=rate, delivered=delivered, samples=len(stamps))


def check_jitter(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Stamp jitter: the 95th percentile of |period − median period|."""
    stamps = _baseline_stamps(g)
    limit = f"≤ {_ms(tol.jitter_limit)}"
    if len(stamps) < 10:
        return Result.skip("jitter", f"{len(stamps)} samples in the baseline window", limit)
    rate = median_rate(stamps)
    j95 = jitter(stamps, 1.0 / rate, 95.0)
    j50 = jitter(stamps, 1.0 / rate, 50.0)
    return Result.verdict("jitter", j95 <= tol.jitter_limit, f"p95 {_ms(j95)} (p50 {_ms(j50)})",
                          limit, p95_s=j95, p50_s=j50)


#: the phases the driver must publish through (not "inactive": no sample before active)
ACTIVE_PHASES = ("baseline", "direction", "watchdog", "source", "reactivated", "final")


def check_continuity(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """The longest time without a joint_states sample in the phases the driver is active.

    Between two samples the gap is that of their stamps (the driver's clock: a stall of the
    checker, which receives a burst afterwards, is not the driver's); from a phase's start
    to its first sample and from its last sample to its end, on the checker's clock, so a
    driver that died has a gap to the end. One long gap is the fault here (a hung or dead
    driver), so this is the maximum.
    """
    limit = f"≤ {tol.max_gap:g} s"
    worst, where = 0.0, ""
    for phase in ACTIVE_PHASES:
        if phase not in g.phases:
            continue
        t0, t1 = g.phases[phase]
        recs = [r for r in g.joints if t0 <= r.recv <= t1]
        if not recs:
            gaps = [(t1 - t0, t0)]
        else:
            gaps = [(recs[0].recv - t0, t0), (t1 - recs[-1].recv, recs[-1].recv)]
            gaps += [((b.stamp_ns - a.stamp_ns) * 1e-9, a.recv)
                     for a, b in zip(recs, recs[1:], strict=False)]
        gap, at = max(gaps)
        if gap > worst:
            worst, where = gap, f"{phase}, {at - t0:.2f} s into it"
    if not where:
        return Result.skip("continuity", "no phase with the driver active ran", limit)
    ok = worst <= tol.max_gap
    detail = "" if ok else f"no sample for {worst:.2f} s ({where}): did the driver stop?"
    return Result.verdict("continuity", ok, f"longest gap {_ms(worst)} ({where})", limit,
                          detail, max_gap_s=worst)


def check_monotonic(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Stamps strictly increase on each sensor topic (the whole run)."""
    counts = {"joint_states": non_increasing([r.stamp_ns for r in g.joints]),
              "pressures": non_increasing([r.stamp_ns for r in g.pressures]),
              "handle_wrench": non_increasing([r.stamp_ns for r in g.wrenches])}
    n = len(g.joints) + len(g.pressures) + len(g.wrenches)
    if n == 0:
        return Result.skip("monotonic", "no sensor message received")
    total = sum(counts.values())
    detail = ", ".join(f"{t}: {c}" for t, c in counts.items() if c)
    return Result.verdict("monotonic", total == 0, f"{total} not newer than the previous",
                          "0", detail, **counts)


def check_same_stamp(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """The three sensor messages of each sample carry the same stamp."""
    streams = [[r.stamp_ns for r in g.in_phase(recs, "baseline")]
               for recs in (g.joints, g.pressures, g.wrenches)]
    limit = f"≥ {tol.same_stamp_min * 100:g} %"
    if any(len(s) == 0 for s in streams):
        return Result.skip("same_stamp", "a sensor topic sent nothing in the baseline window",
                           limit)
    frac = matched_fraction(*streams)
    return Result.verdict("same_stamp", frac >= tol.same_stamp_min,
                          f"{frac * 100:.1f} % on all three", limit, matched=frac)


def check_clock(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """The median age of a sample (checker's ROS time − stamp)."""
    ages = [r.age for r in g.in_phase(g.joints, "baseline")]
    limit = f"{-exp.future_tolerance * 1e3:g} … {tol.clock_tolerance * 1e3:g} ms"
    if len(ages) < 10:
        return Result.skip("clock", f"{len(ages)} samples in the baseline window", limit)
    med, p95 = median(ages), percentile(ages, 95.0)
    ok = -exp.future_tolerance <= med <= tol.clock_tolerance
    detail = "" if ok else ("stamped ahead of the checker's clock" if med < 0 else
                            "stamps far behind the checker's clock (not ROS time? sim time?)")
    return Result.verdict("clock", ok, f"median age {_ms(med)} (p95 {_ms(p95)})", limit,
                          detail, median_age_s=med, p95_age_s=p95)


# ------------------------------------------------------------------ units ------------------
def check_pressure_range(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Every pressure inside [vapour floor, relief] (with the margin)."""
    Ps = [r.P for r in g.pressures if r.problem is None and r.P is not None]
    margin = tol.pressure_margin_for(exp.rig.sensors.noise_pressure)
    lo_lim, hi_lim = exp.p_floor - margin, exp.limits.P_relief + margin
    limit = f"{lo_lim / 1e6:.3f} … {hi_lim / 1e6:.3f} MPa"
    if not Ps:
        return Result.skip("pressure_range", "no valid pressures message (see names, finite)",
                           limit)
    lo = [min(P[i] for P in Ps) for i in range(4)]
    hi = [max(P[i] for P in Ps) for i in range(4)]
    ok = min(lo) >= lo_lim and max(hi) <= hi_lim
    detail = "; ".join(f"{n} {a / 1e6:.3f} … {b / 1e6:.3f} MPa"
                       for n, a, b in zip(PRESSURE_NAMES, lo, hi, strict=True)
                       if a < lo_lim or b > hi_lim)
    return Result.verdict("pressure_range", ok, f"{min(lo) / 1e6:.3f} … {max(hi) / 1e6:.3f} MPa",
                          limit, detail, min_pa=dict(zip(PRESSURE_NAMES, lo, strict=True)),
                          max_pa=dict(zip(PRESSURE_NAMES, hi, strict=True)))


def check_gravity(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """(F_a + F_human)/G of the pitch joint under zero flow, from the pressures and the effort."""
    limit = f"{tol.gravity_min:g} … {tol.gravity_max:g}"
    js = _valid(g.in_phase(g.joints, "baseline"))
    P = {r.stamp_ns: r.P for r in g.in_phase(g.pressures, "baseline")
         if r.problem is None and r.P is not None}
    W = {r.stamp_ns: r.F for r in g.in_phase(g.wrenches, "baseline")
         if r.problem is None and r.F is not None}
    pairs = [(j, P[j.stamp_ns], W.get(j.stamp_ns, (0.0, 0.0))) for j in js if j.stamp_ns in P]
    if len(pairs) < 10:
        return Result.skip("gravity", "fewer than 10 valid joint_states + pressures samples "
                           "with the same stamp (see names, finite, same_stamp)", limit)
    q_med = (median([j.q[0] for j, _, _ in pairs]), median([j.q[1] for j, _, _ in pairs]))
    travel = exp.limits.theta_range[1] - exp.limits.theta_range[0]
    if exp.travel_margin(q_med)[0] < tol.travel_keep * travel:
        return Result.skip("gravity", f"pitch {q_med[0]:.3f} rad is at a hard stop: the stop, "
                           "not the actuator, may hold the arm", limit)
    G = exp.gravity(q_med)[0]
    r_p = median([(exp.actuator_force(j.q, p)[0] + exp.human_force(j.q, w)[0])
                  / exp.gravity(j.q)[0] for j, p, w in pairs])
    ratios = {"pressures": r_p}
    with_effort = [(j, w) for j, _, w in pairs if j.effort is not None]
    if with_effort:
        ratios["effort"] = median([(j.effort[0] + exp.human_force(j.q, w)[0])
                                   / exp.gravity(j.q)[0] for j, w in with_effort])
    ok = all(tol.gravity_min <= r <= tol.gravity_max for r in ratios.values())
    measured = ", ".join(f"{k} {v:.3f}" for k, v in ratios.items()) + f" (G = {G:.4g} N·m)"
    P_cap = median([p[0] for _, p, _ in pairs])
    P_hold = exp.holding_pressure(q_med)
    detail = "" if ok else "; ".join(
        f"(F_a + F_human)/G from the {k} is {v:.3g}"
        for k, v in ratios.items() if not tol.gravity_min <= v <= tol.gravity_max)
    if not tol.gravity_min <= r_p <= tol.gravity_max:
        detail += (f"; the cap pressure is {P_cap / 1e6:.4g} MPa where holding the arm takes "
                   f"{P_hold / 1e6:.4g} MPa (ratio {P_cap / P_hold:.3g}: pressures in bar, kPa, "
                   "psi? gauge vs absolute? the channels swapped?)")
    if not with_effort:
        detail = (detail + "; " if detail else "") + "joint_states carries no effort (optional)"
    return Result.verdict("gravity", ok, measured, limit, detail, gravity_torque=G,
                          cap_pressure=P_cap, holding_pressure=P_hold, **ratios)


# ------------------------------------------------------------------ motion -----------------
def check_zero_hold(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Zero flow commanded over the baseline window: drift and speed of each joint."""
    js = _valid(g.in_phase(g.joints, "baseline"))
    thr = _thresholds(tol)
    limit = (f"drift ≤ {tol.drift_theta:g} rad, {tol.drift_x:g} m; p90 speed < "
             f"{thr[0]:g} rad/s, {thr[1]:g} m/s")
    if len(js) < 2 * SPEED_WINDOW:
        return _no_samples("zero_hold")
    t0, t1 = js[0].recv, js[-1].recv
    drift = [abs(_position(js, i, t1 - EDGE_WINDOW, t1) - _position(js, i, t0, t0 + EDGE_WINDOW))
             for i in (0, 1)]
    speed = [percentile([abs(v) for v in _speeds(js, i)[1]], 90.0) for i in (0, 1)]
    ok = (drift[0] <= tol.drift_theta and drift[1] <= tol.drift_x
          and speed[0] < thr[0] and speed[1] < thr[1])
    measured = (f"drift {drift[0]:.2g} rad, {drift[1]:.2g} m; p90 speed {speed[0]:.2g} rad/s, "
                f"{speed[1]:.2g} m/s over {t1 - t0:.1f} s")
    return Result.verdict("zero_hold", ok, measured, limit, drift=drift, p90_speed=speed)


def _move_ratio(js: Sequence[JointRec], m: Move) -> tuple[float, float]:
    """(measured/expected mean speed over the move's second half, displacement) of one move.

    Speeds from positions (medians over 20 ms at each end): the mean over half the move
    averages out the open-loop ringing of the hydraulics.
    """
    mid = 0.5 * (m.t0 + m.t1)
    w = 0.2 * EDGE_WINDOW
    q_mid = _position(js, m.joint, mid - 0.5 * w, mid + 0.5 * w)
    q_end = _position(js, m.joint, m.t1 - w, m.t1)
    v = (q_end - q_mid) / (m.t1 - 0.5 * w - mid)
    dq = q_end - _position(js, m.joint, m.t0 - EDGE_WINDOW, m.t0)
    return v / m.expected, dq


def check_direction(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Each joint and sign: measured/expected speed of a small test flow."""
    limit = f"{tol.direction_min:g} … {tol.direction_max:g} (measured/expected speed)"
    moves = [m for m in g.moves if m.phase == "direction"]
    if "direction" in g.skipped:
        return Result.skip("direction", g.skipped["direction"], limit)
    if "direction" not in g.phases:
        return Result.skip("direction", "the direction phase did not run", limit)
    t0, t1 = g.phases["direction"]
    js = _valid(g.joints_between(t0 - 2 * EDGE_WINDOW, t1))
    if len(js) < 2 * SPEED_WINDOW:
        return _no_samples("direction")
    figures, bad, notes = {}, [], []
    for m in moves:
        key = f"{JOINTS[m.joint]}{'+' if m.sign > 0 else '-'}"
        if m.skipped:
            notes.append(f"{key} not commanded: {m.skipped}")
            continue
        ratio, dq = _move_ratio(js, m)
        figures[key] = ratio
        if not (tol.direction_min <= ratio <= tol.direction_max) or not dq * m.sign > 0:
            why = ("no samples" if not (math.isfinite(ratio) and math.isfinite(dq)) else
                   "the wrong way" if ratio < 0 or dq * m.sign < 0 else
                   "no motion" if abs(ratio) < 1e-3 else
                   "too slow" if ratio < tol.direction_min else "too fast")
            bad.append(f"{key}: {why} (speed {ratio:.3g} × expected, moved "
                       f"{dq:+.3g} {UNITS[m.joint]} for a flow of {m.flow:+.3g} m^3/s)")
    if not figures:
        return Result.skip("direction", "; ".join(notes) or "no motion was commanded", limit)
    measured = ", ".join(f"{k} {v:.2f}" for k, v in figures.items())
    return Result.verdict("direction", not bad, measured, limit, "; ".join([*bad, *notes]),
                          ratios=figures)


def _stop_delay(js: Sequence[JointRec], joint: int, t_from: float, threshold: float
                ) -> tuple[float | None, float]:
    """(seconds from ``t_from`` until the joint stopped, its speed just before ``t_from``).

    Stopped: its mean speed over :data:`STOP_WINDOW` fell below ``threshold`` for good
    (:func:`hpa_driver_check.stats.stop_time`); None when no sample came after ``t_from``.
    """
    times = [r.recv for r in js]
    q = [r.q[joint] for r in js]
    before = window_median(times, [r.qd[joint] for r in js], t_from - EDGE_WINDOW, t_from)
    stopped = stop_time(times, q, threshold, STOP_WINDOW, t_from, before)
    return (None if stopped is None else stopped - t_from), before


def check_watchdog(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Stop commanding during a motion: the arm stops within the timeout + the margin."""
    budget = g.command_timeout + tol.watchdog_margin
    limit = (f"≤ {budget:.3g} s ({g.command_timeout:g} s command timeout from "
             f"{g.command_timeout_from} + {tol.watchdog_margin:g} s)")
    if "watchdog" in g.skipped:
        return Result.skip("watchdog", g.skipped["watchdog"], limit)
    t_last = g.watchdog_last_command
    js = _valid(g.in_phase(g.joints, "watchdog"))
    if t_last is None or len(js) < 2 * SPEED_WINDOW:
        return _no_samples("watchdog")
    moves = [m for m in g.moves if m.phase == "watchdog" and not m.skipped]
    thr = _thresholds(tol)
    delays, bad, notes = {}, [], []
    for m in moves:
        delay, before = _stop_delay(js, m.joint, t_last, thr[m.joint])
        name = JOINTS[m.joint]
        if not abs(before) >= 0.5 * abs(m.expected):  # NaN: no sample, not moving
            notes.append(f"{name} was not moving when the commands stopped ({before:.3g} "
                         f"{UNITS[m.joint]}/s; see direction)")
            continue
        if delay is None:
            bad.append(f"{name}: no sample after the commands stopped")
            continue
        delays[name] = delay
        if delay > budget:
            bad.append(f"{name} still moving {delay:.3g} s after the last command")
    if not delays and not bad:
        return Result.skip("watchdog", "; ".join(notes) or "no motion was commanded", limit)
    measured = ", ".join(f"{k} stopped after {v:.3f} s" for k, v in delays.items()) or "-"
    return Result.verdict("watchdog", not bad, measured, limit, "; ".join([*bad, *notes]),
                          stop_delay_s=delays, command_timeout_s=g.command_timeout)


def driver_errors(g: Gathered, t_from: float) -> list[DiagRec]:
    """The ERROR statuses on /diagnostics since ``t_from`` that come from the driver.

    The driver's are those named ``<diag_prefix>...`` (``hpa_plant: loop``); when no status
    of that name ever came (a driver that names its statuses otherwise), every status counts.
    """
    recs = g.diagnostics
    if g.diag_prefix and any(d.name.startswith(g.diag_prefix) for d in recs):
        recs = [d for d in recs if d.name.startswith(g.diag_prefix)]
    return [d for d in recs if d.recv >= t_from and d.level == ERROR_LEVEL]


def check_single_source(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """A second flow_command publisher: the arm stops, the driver reports ERROR."""
    limit = (f"stop ≤ {tol.source_stop_limit:g} s, ERROR ≤ {tol.source_error_limit:g} s after "
             "the second publisher appears")
    if g.driver_params.get("plant.command_source") == "":
        return Result.verdict("single_source", False, "plant.command_source ''", limit,
                              "the driver accepts any publisher (plant.command_source is empty)")
    if "source" in g.skipped:
        return Result.skip("single_source", g.skipped["source"], limit)
    t_i = g.intruder_created
    js = _valid(g.in_phase(g.joints, "source"))
    if t_i is None or len(js) < 2 * SPEED_WINDOW:
        return _no_samples("single_source")
    moves = [m for m in g.moves if m.phase == "source" and not m.skipped]
    if not moves:
        return Result.skip("single_source", "no motion was commanded", limit)
    m = moves[0]
    delay, before = _stop_delay(js, m.joint, t_i, _thresholds(tol)[m.joint])
    if not abs(before) >= 0.5 * abs(m.expected):
        return Result.skip("single_source", f"{JOINTS[m.joint]} was not moving before the "
                           f"second publisher appeared ({before:.3g} {UNITS[m.joint]}/s; see "
                           "direction)", limit)
    errors = driver_errors(g, t_i)
    err_delay = errors[0].recv - t_i if errors else None
    problems = []
    if delay is None:
        problems.append("no sample after the second publisher appeared")
    elif delay > tol.source_stop_limit:
        problems.append(f"still moving {delay:.3g} s after the second publisher appeared")
    if err_delay is None:
        problems.append("no ERROR status on /diagnostics"
                        + (f" from {g.diag_prefix}*" if g.diag_prefix else ""))
    elif err_delay > tol.source_error_limit:
        problems.append(f"ERROR only after {err_delay:.3g} s")
    measured = (f"stopped after {delay:.3f} s" if delay is not None else "no samples") + ", " + (
        f"ERROR {err_delay:.3f} s" if err_delay is not None else "no ERROR")
    detail = "; ".join(problems)
    if errors:
        detail = (detail + "; " if detail else "") + f"{errors[0].name}: {errors[0].message}"
    return Result.verdict("single_source", not problems, measured, limit, detail,
                          stop_delay_s=delay, error_delay_s=err_delay)


# ------------------------------------------------------------------ lifecycle --------------
def check_lifecycle(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Every transition asked reached the state the lifecycle defines."""
    limit = "each transition reaches its state"
    if "lifecycle" in g.skipped:
        return Result.skip("lifecycle", g.skipped["lifecycle"], limit)
    if not g.transitions:
        return Result.skip("lifecycle", "no transition was asked", limit)
    bad = [f"{t.name}: {t.reached} (expected {t.expected}){' ' + t.detail if t.detail else ''}"
           for t in g.transitions if not t.ok]
    path = " → ".join(t.name for t in g.transitions)
    return Result.verdict("lifecycle", not bad,
                          f"{len(g.transitions) - len(bad)}/{len(g.transitions)} ({path})", limit,
                          "; ".join(bad), transitions=[(t.name, t.expected, t.reached)
                                                       for t in g.transitions])


def check_inactive_hold(g: Gathered, exp: Expectation, tol: Tolerances) -> Result:
    """Flows commanded while inactive: the position after re-activation equals the one before."""
    limit = f"≤ {tol.drift_theta:g} rad, {tol.drift_x:g} m"
    if "lifecycle" in g.skipped:
        return Result.skip("inactive_hold", g.skipped["lifecycle"], limit)
    if "inactive" not in g.phases or "reactivated" not in g.phases:
        return Result.skip("inactive_hold", g.skipped.get("inactive", "the inactive phase did "
                                                             "not run (see lifecycle)"), limit)
    t_de, _ = g.phases["inactive"]
    t_re, t_end = g.phases["reactivated"]
    js = _valid(g.joints_between(t_de - 2 * EDGE_WINDOW, t_end))
    before = [r for r in js if r.recv <= t_de]
    after = [r for r in js if r.recv >= t_re]
    during = [r for r in js if t_de < r.recv < t_re]
    if len(before) < 5 or len(after) < 5:
        return _no_samples("inactive_hold", "too few valid samples before deactivate or after "
                           "activate")
    drift = []
    for i in (0, 1):
        q0 = median([r.q[i] for r in before[-int(EDGE_WINDOW * exp.control_rate):]])
        q1 = median([r.q[i] for r in after[:int(EDGE_WINDOW * exp.control_rate)]])
        d = abs(q1 - q0)
        if during:
            d = max(d, percentile([abs(r.q[i] - q0) for r in during], 90.0))
        drift.append(d)
    ok = drift[0] <= tol.drift_theta and drift[1] <= tol.drift_x
    note = f"{len(during)} samples while inactive" if during else ""
    return Result.verdict("inactive_hold", ok, f"moved {drift[0]:.2g} rad, {drift[1]:.2g} m",
                          limit, note, drift=drift, samples_inactive=len(during))


_FUNCS: dict[str, Callable[[Gathered, Expectation, Tolerances], Result]] = {
    "types": check_types, "names": check_names, "finite": check_finite, "frame": check_frame,
    "rate": check_rate, "jitter": check_jitter, "continuity": check_continuity,
    "monotonic": check_monotonic,
    "same_stamp": check_same_stamp, "clock": check_clock,
    "pressure_range": check_pressure_range, "gravity": check_gravity,
    "zero_hold": check_zero_hold, "direction": check_direction, "watchdog": check_watchdog,
    "single_source": check_single_source, "lifecycle": check_lifecycle,
    "inactive_hold": check_inactive_hold,
}
assert list(_FUNCS) == list(CHECKS) == list(PHASES)


def evaluate(g: Gathered, exp: Expectation, tol: Tolerances,
             ids: Sequence[str] | None = None) -> list[Result]:
    """The results of the checks ``ids`` (default all), in the order of :data:`CHECKS`."""
    want = set(CHECKS if ids is None else ids)
    return [_FUNCS[cid](g, exp, tol) for cid in CHECKS if cid in want]
