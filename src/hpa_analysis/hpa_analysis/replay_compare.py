"""Comparison of replayed controller outputs with the recorded ones, sample by sample."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .columns import FLOW_NAMES
from .replay_inputs import ReplayInputs, _bits


@dataclass
class Mismatch:
    """One differing value."""

    index: int
    stamp_ns: int
    topic: str
    field: str
    recorded: float | None
    replayed: float | None

    @property
    def abs_diff(self) -> float:
        """|replayed − recorded| (NaN when one side is missing or NaN)."""
        if self.recorded is None or self.replayed is None:
            return math.nan
        return abs(self.replayed - self.recorded)

    def as_dict(self, scale: float | None = None) -> dict[str, Any]:
        """JSON-friendly."""
        d = {"index": self.index, "stamp_ns": self.stamp_ns, "t": self.stamp_ns / 1e9,
             "topic": self.topic, "field": self.field, "recorded": _json_num(self.recorded),
             "replayed": _json_num(self.replayed), "abs_diff": _json_num(self.abs_diff)}
        if scale:
            d["rel_diff"] = _json_num(self.abs_diff / scale)
        return d


@dataclass
class Comparison:
    """Result of comparing replayed with recorded outputs."""

    samples: int = 0
    compared_states: int = 0
    compared_flows: int = 0
    recorded_missing: int = 0
    replay_missing: int = 0
    replay_missing_first: int | None = None
    mismatches: list[Mismatch] = field(default_factory=list)
    n_mismatched_values: int = 0
    per_field: dict[str, dict[str, Any]] = field(default_factory=dict)
    max_rel_diff: float = 0.0
    max_abs_diff: dict[str, float] = field(default_factory=dict)
    scales: dict[str, float] = field(default_factory=dict)
    tolerance: float = 0.0

    @property
    def passed(self) -> bool:
        """No value differs and the replay answered every sample."""
        return (self.n_mismatched_values == 0 and self.replay_missing == 0
                and (self.compared_states + self.compared_flows) > 0)


def _json_num(v: float | None) -> float | str | None:
    if v is None:
        return None
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _scales(recorded_states: Mapping[int, Mapping[str, float]],
            recorded_flows: Mapping[int, tuple[float, float]]) -> dict[str, float]:
    sc: dict[str, float] = {}
    for st in recorded_states.values():
        for k, v in st.items():
            key = "controller_state." + k
            if math.isfinite(v):
                sc[key] = max(sc.get(key, 0.0), abs(v))
    for q in recorded_flows.values():
        for name, v in zip(FLOW_NAMES, q, strict=True):
            key = "flow_command." + name
            if math.isfinite(v):
                sc[key] = max(sc.get(key, 0.0), abs(v))
    return sc


def _differs(a: float, b: float, tol: float, scale: float) -> bool:
    if tol == 0.0:
        return _bits(a) != _bits(b)
    if math.isnan(a) or math.isnan(b):
        return not (math.isnan(a) and math.isnan(b))
    if math.isinf(a) or math.isinf(b):
        return a != b
    return abs(a - b) > tol * scale


def compare(seq: Sequence[int], replayed: Mapping[int, tuple[Mapping[str, float] | None,
                                                             tuple[float, float] | None]],
            inp: ReplayInputs, tolerance: float = 0.0, keep: int = 50) -> Comparison:
    """Compare replayed outputs with the recorded ones.

    Parameters
    ----------
    seq : sequence of int
        Processed sample stamps, in order.
    replayed : mapping
        Stamp → ``(controller_state as {name: value} or None, (Q_theta, Q_x) or None)``.
    inp : ReplayInputs
        Recorded outputs.
    tolerance : float
        0: bit-exact; else ``|replayed − recorded| ≤ tolerance × scale`` with scale the
        field's largest recorded |value| (NaN must match NaN).
    keep : int
        Mismatches kept in detail (the first ones).

    Returns
    -------
    Comparison

    """
    cmp = Comparison(samples=len(seq), tolerance=tolerance)
    cmp.scales = _scales(inp.states, inp.flows)
    tiny = 1e-300

    def check(k: int, ns: int, topic: str, name: str, rec: float | None, rep: float | None):
        key = f"{topic}.{name}"
        scale = max(cmp.scales.get(key, 0.0), tiny)
        if rec is not None and rep is not None:
            d = abs(rep - rec)
            if math.isfinite(d):
                cmp.max_abs_diff[key] = max(cmp.max_abs_diff.get(key, 0.0), d)
                cmp.max_rel_diff = max(cmp.max_rel_diff, d / scale if scale > tiny else
                                       (0.0 if d == 0 else math.inf))
            if not _differs(rec, rep, tolerance, scale):
                return
        cmp.n_mismatched_values += 1
        pf = cmp.per_field.setdefault(key, {"count": 0, "first_index": k, "first_stamp_ns": ns,
                                            "max_abs_diff": 0.0})
        pf["count"] += 1
        mm = Mismatch(k, ns, topic, name, rec, rep)
        if math.isfinite(mm.abs_diff):
            pf["max_abs_diff"] = max(pf["max_abs_diff"], mm.abs_diff)
        if len(cmp.mismatches) < keep:
            cmp.mismatches.append(mm)

    for k, ns in enumerate(seq):
        rec_state, rec_flow = inp.states.get(ns), inp.flows.get(ns)
        rep_state, rep_flow = replayed.get(ns, (None, None))
        if rep_state is None and rep_flow is None:
            cmp.replay_missing += 1
            if cmp.replay_missing_first is None:
                cmp.replay_missing_first = k
            continue
        if rec_state is None and rec_flow is None:
            cmp.recorded_missing += 1
        if rec_state is not None:
            if rep_state is None:
                check(k, ns, "controller_state", "<message>", None, None)
            else:
                cmp.compared_states += 1
                for name in list(rec_state) + [n for n in rep_state if n not in rec_state]:
                    check(k, ns, "controller_state", name, rec_state.get(name),
                          rep_state.get(name))
        if rec_flow is not None:
            if rep_flow is None:
                check(k, ns, "flow_command", "<message>", None, None)
            else:
                cmp.compared_flows += 1
                for name, a, b in zip(FLOW_NAMES, rec_flow, rep_flow, strict=True):
                    check(k, ns, "flow_command", name, a, b)
    return cmp


__all__ = ["Comparison", "Mismatch", "compare"]
