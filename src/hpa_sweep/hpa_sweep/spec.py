"""Sweep files: a base scenario, controllers, axes and seeds, expanded into validated points.

A sweep file is plain YAML (paths relative to the file)::

    name: small
    scenario: amplify_sine          # a name under config/scenarios/ or a path
    params_files: []                # extra ROS parameter files, merged after the defaults
    duration: 0.5                   # s: sets loop.duration of every point
    controllers: [passive, baseline]
    seeds: [1, 2]                   # scenario.sim.seed: the sensor-noise seed
    operator_seeds: [0]             # scenario.operator.profile.seed: multisine phases
    set: {scenario.sim.sensor_delay: 1}   # fixed overrides of every point
    axes:                           # one grid over every non-sampled axis ...
      controller.rho: {values: [3.0, 7.0]}
      transformer.tau: {scale: [1.0, 2.0]}        # factors on the base value
      valve.omega_n: {scale: [1.0, 2.0], with: {controller.model_error.valve_bandwidth: -1}}
                                    # ... moving others by factor ** exponent
      controller.M_v[0]: {linspace: [5.0, 15.0, 3]}   # one element of a vector
      valve.zeta: {logspace: [0.3, 3.0, 3]}
      controller.model_error.inertia: {range: [0.8, 1.2]}   # ... crossed with N samples
      condition:                    # a named set of cases, each a mapping of overrides
        cases: {nominal: {}, slow: {transformer.tau: {scale: 2.0}}}
    sampling: {method: lhs, samples: 20, seed: 3}   # lhs (Latin hypercube) or random
    blocks:                         # optional: several designs, each with axes/sampling/set
      - {name: gains, axes: {...}}

Every point is ``controllers × seeds × operator_seeds × grid × samples``. Axis names are the
dotted parameter names of the schema (``docs/parameters.md``); every point's parameters are
merged and validated by :mod:`hpa_core.loader`, the loader every tool uses, before anything
runs; a bad name or value raises :class:`SweepError` naming it and the sweep file. A point's
controller is its ``controller.kind``.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from hpa_core.config import config_dir, deep_merge, parse_yaml
from hpa_core.params import ConfigError, ParamSpec, iter_specs, unflatten
from hpa_core.setup_run import RunConfig, default_files, scenario_path

from hpa_core import loader

__all__ = ["SweepError", "Axis", "Point", "Sweep", "load_sweep", "known_parameters"]

CONTROLLERS = ("passive", "baseline", "none")
FIXED_COLUMNS = ("point", "block", "controller", "seed", "operator_seed")
"""Leading columns of every row; the axis columns follow, then ``status``."""

_TOP_KEYS = {"name", "description", "scenario", "params_files", "duration", "controllers",
             "seeds", "operator_seeds", "set", "axes", "sampling", "blocks"}
_BLOCK_KEYS = {"name", "set", "axes", "sampling"}
_AXIS_KINDS = ("values", "scale", "linspace", "logspace", "range", "cases")
_INDEXED = re.compile(r"^(?P<name>[A-Za-z0-9_.]+)\[(?P<index>\d+)\]$")


class SweepError(ValueError):
    """A sweep file that cannot run; the message is one line naming the culprit."""


def known_parameters() -> dict[str, ParamSpec]:
    """Every dotted parameter name of the physics schema (rig, controller, scenario, guidance).

    The nodes' own settings (``timing.*``, watchdogs) change nothing offline: not sweepable.
    """
    return {s.name: s for sec in loader.CORE_SECTIONS for s in iter_specs(sec.cls, sec.prefix)}


@dataclass(frozen=True)
class Axis:
    """One swept quantity.

    Attributes
    ----------
    name : str
        Dotted parameter (optionally ``name[i]`` for one vector element), or any label for
        a ``cases`` axis.
    kind : str
        ``values``, ``scale``, ``linspace``, ``logspace`` (grid axes), ``range`` (sampled) or
        ``cases``.
    values : tuple
        Grid values (absolute, or factors for ``scale``; case names for ``cases``).
    lo, hi : float
        Bounds of a sampled axis.
    cases : dict
        Case name to its overrides (``cases`` axes).
    linked : dict
        Parameters a ``scale`` axis moves with it: name to exponent (factor ** exponent).

    """

    name: str
    kind: str
    values: tuple = ()
    lo: float = math.nan
    hi: float = math.nan
    cases: dict[str, dict[str, Any]] = field(default_factory=dict)
    linked: dict[str, float] = field(default_factory=dict)

    @property
    def column(self) -> str:
        """The table column: the name, with ``:scale`` for a scale axis (the factor)."""
        return f"{self.name}:scale" if self.kind == "scale" else self.name

    @property
    def sampled(self) -> bool:
        """True for a ``range`` axis (values drawn by the block's sampling)."""
        return self.kind == "range"


@dataclass(frozen=True)
class Point:
    """One run of the sweep: its identity, its axis values and its validated parameter tree."""

    id: str
    block: str
    controller: str
    seed: int
    operator_seed: int | None
    axes: dict[str, Any]
    tree: dict[str, Any]

    def payload(self) -> dict[str, Any]:
        """What a worker needs (no file access): the merged tree and the controller."""
        return {"id": self.id, "tree": self.tree, "controller": self.controller}

    def columns(self) -> dict[str, Any]:
        """The row's leading columns: fixed ones and the axis values."""
        return {"point": self.id, "block": self.block, "controller": self.controller,
                "seed": self.seed, "operator_seed": self.operator_seed, **self.axes}


@dataclass
class Sweep:
    """An expanded sweep: its name, the axis columns in order and every point."""

    name: str
    description: str
    path: Path
    axis_columns: list[str]
    points: list[Point]


# ------------------------------------------------------------------------------ parsing ----
def _where(path: Path, what: str) -> str:
    return f"{path.name}: {what}"


def _split_index(name: str) -> tuple[str, int | None]:
    m = _INDEXED.match(name)
    return (m["name"], int(m["index"])) if m else (name, None)


def _check_name(name: str, known: Mapping[str, ParamSpec], where: str, what: str = "") -> ParamSpec:
    base, index = _split_index(name)
    spec = known.get(base)
    if spec is None:
        close = difflib.get_close_matches(base, list(known), n=1)
        hint = f" (did you mean {close[0]}?)" if close else " (see docs/parameters.md)"
        raise SweepError(f"{where}: {what}{name!r} is not a parameter{hint}")
    if index is not None:
        if spec.type is not tuple:
            raise SweepError(f"{where}: {base} is not a vector, {name!r} has no element")
        if spec.length is not None and index >= spec.length:
            raise SweepError(f"{where}: {base} has {spec.length} elements, {name!r} is out of range")
    return spec


def _element_spec(spec: ParamSpec, indexed: bool) -> ParamSpec:
    """The spec one value of an axis is checked against (a vector element is a float)."""
    if indexed:
        import dataclasses as dc

        return dc.replace(spec, type=float, length=None)
    return spec


def _check_value(spec: ParamSpec, value: Any, where: str) -> Any:
    try:
        return spec.check(value)
    except ConfigError as exc:
        raise SweepError(f"{where}: {exc}") from None


def _numbers(raw: Any, n: int | None, where: str) -> list[float]:
    if not isinstance(raw, list) or (n is not None and len(raw) != n) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in raw):
        size = f"{n} numbers" if n else "a list of numbers"
        raise SweepError(f"{where}: expected {size}, got {raw!r}")
    return [float(v) for v in raw]


def _parse_axis(name: str, raw: Any, known: Mapping[str, ParamSpec], where: str) -> Axis:
    where = f"{where} axis {name}"
    linked: dict[str, float] = {}
    if isinstance(raw, Mapping) and "with" in raw and "scale" in raw:
        linked = _parse_linked(raw["with"], known, where)
        raw = {k: v for k, v in raw.items() if k != "with"}
    if not isinstance(raw, Mapping) or len(raw) != 1 or next(iter(raw)) not in _AXIS_KINDS:
        raise SweepError(f"{where}: expected one of {{{', '.join(_AXIS_KINDS)}}}: ... "
                         f"(and with: for a scale axis), got {raw!r}")
    kind, body = next(iter(raw.items()))
    if kind == "cases":
        if not isinstance(body, Mapping) or not body:
            raise SweepError(f"{where}: cases must map case names to overrides")
        cases = {}
        for case, ov in body.items():
            cases[str(case)] = _parse_overrides(ov or {}, known, f"{where} case {case}")
        return Axis(name, "cases", tuple(cases), cases=cases)
    base, index = _split_index(name)
    spec = _check_name(name, known, where.rsplit(" axis ", 1)[0], "axis ")
    one = _element_spec(spec, index is not None)
    numeric = one.type in (float, int)
    if kind != "values" and not numeric:
        raise SweepError(f"{where}: {kind} needs a numeric parameter, {base} is {one.type.__name__}")
    if kind == "values":
        if not isinstance(body, list) or not body:
            raise SweepError(f"{where}: values must be a non-empty list, got {body!r}")
        return Axis(name, kind, tuple(_check_value(one, v, f"{where} value {v!r}") for v in body))
    if kind == "scale":
        return Axis(name, kind, tuple(_numbers(body, None, where)), linked=linked)
    if kind in ("linspace", "logspace"):
        lo, hi, n = _numbers(body, 3, where + " [lo, hi, n]")
        if n < 1 or n != int(n):
            raise SweepError(f"{where}: n must be a positive integer, got {n:g}")
        if kind == "logspace" and not (lo > 0 and hi > 0):
            raise SweepError(f"{where}: logspace bounds must be > 0")
        vals = (np.linspace(lo, hi, int(n)) if kind == "linspace"
                else np.geomspace(lo, hi, int(n)))
        vals = [_cast(one, float(f"{v:.12g}")) for v in vals]  # 2e5, not 200000.00000000003
        return Axis(name, kind, tuple(_check_value(one, v, f"{where} value {v!r}") for v in vals))
    lo, hi = _numbers(body, 2, where + " [lo, hi]")
    if not lo < hi:
        raise SweepError(f"{where}: range needs lo < hi, got [{lo:g}, {hi:g}]")
    for v in (lo, hi):
        _check_value(one, _cast(one, v), f"{where} bound {v:g}")
    return Axis(name, "range", lo=lo, hi=hi)


def _parse_linked(raw: Any, known: Mapping[str, ParamSpec], where: str) -> dict[str, float]:
    """``with: {name: exponent}``: parameters scaled by factor ** exponent with a scale axis."""
    if not isinstance(raw, Mapping) or not raw:
        raise SweepError(f"{where}: with must map parameter names to exponents, got {raw!r}")
    out = {}
    for name, e in raw.items():
        spec = _check_name(str(name), known, f"{where} with")
        if _element_spec(spec, _split_index(str(name))[1] is not None).type not in (float, int):
            raise SweepError(f"{where} with: {name} is not numeric")
        if isinstance(e, bool) or not isinstance(e, (int, float)):
            raise SweepError(f"{where} with: {name}: expected an exponent (a number), got {e!r}")
        out[str(name)] = float(e)
    return out


def _cast(spec: ParamSpec, v: float) -> Any:
    return int(round(v)) if spec.type is int else float(v)


def _parse_overrides(raw: Any, known: Mapping[str, ParamSpec], where: str) -> dict[str, Any]:
    """``{dotted: value | {scale: f}}``, names and plain values checked against the schema."""
    if not isinstance(raw, Mapping):
        raise SweepError(f"{where}: expected a mapping of parameter names to values, got {raw!r}")
    out = {}
    for name, v in raw.items():
        name = str(name)
        spec = _check_name(name, known, where)
        one = _element_spec(spec, _split_index(name)[1] is not None)
        if isinstance(v, Mapping):
            if set(v) != {"scale"} or isinstance(v["scale"], bool) or not isinstance(
                    v["scale"], (int, float)):
                raise SweepError(f"{where}: {name}: expected a value or {{scale: factor}}, got {v!r}")
            out[name] = {"scale": float(v["scale"])}
        else:
            out[name] = _check_value(one, v, f"{where}: {name} = {v!r}")
    return out


def _samples(axes: list[Axis], sampling: Mapping[str, Any] | None, where: str) -> list[dict[str, float]]:
    """N draws of the sampled axes (one empty draw when there are none)."""
    sampled = [a for a in axes if a.sampled]
    if not sampled:
        if sampling:
            raise SweepError(f"{where}: sampling given but no axis has a range")
        return [{}]
    if not isinstance(sampling, Mapping):
        raise SweepError(f"{where}: axes {', '.join(a.name for a in sampled)} have a range: "
                         "give sampling: {method: lhs|random, samples: N, seed: S}")
    unknown = set(sampling) - {"method", "samples", "seed"}
    if unknown:
        raise SweepError(f"{where}: sampling: unknown key {sorted(unknown)[0]!r}")
    method, n, seed = sampling.get("method", "lhs"), sampling.get("samples"), sampling.get("seed", 0)
    if method not in ("lhs", "random"):
        raise SweepError(f"{where}: sampling.method must be lhs or random, got {method!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SweepError(f"{where}: sampling.samples must be a positive integer, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"{where}: sampling.seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(seed)
    d = len(sampled)
    if method == "random":
        u = rng.random((n, d))
    else:  # Latin hypercube: one sample in each of n equal strata per axis, strata shuffled
        u = (np.stack([rng.permutation(n) for _ in range(d)], axis=1) + rng.random((n, d))) / n
    return [{a.name: float(a.lo + (a.hi - a.lo) * u[i, j]) for j, a in enumerate(sampled)}
            for i in range(n)]


# ---------------------------------------------------------------------------- expansion ----
def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def effective_value(run: RunConfig, name: str) -> Any:
    """The validated value of a dotted parameter (``name[i]`` for an element) in ``run``."""
    base, index = _split_index(name)
    head, _, rest = base.partition(".")
    if head == "scenario":
        v = _get(run.scenario, rest)
    elif head == "loop":
        v = _get(run.loop, rest)
    elif head == "controller":
        v = _get(run.controller, rest)
    elif head == "guidance":
        v = _get(run.guidance, rest)
    else:
        v = _get(run.rig, base)
    return v[index] if index is not None else v


def _apply(tree: dict[str, Any], overrides: Mapping[str, Any], base: RunConfig) -> None:
    """Merge dotted overrides into ``tree``.

    ``{scale: f}`` multiplies the base value, ``name[i]`` replaces one element of the base vector.
    """
    flat: dict[str, Any] = {}
    vectors: dict[str, list[Any]] = {}
    for name, v in overrides.items():
        if isinstance(v, Mapping):
            v = effective_value(base, name) * v["scale"]
        key, index = _split_index(name)
        if index is None:
            flat[key] = list(v) if isinstance(v, tuple) else v
        else:
            vec = vectors.setdefault(key, list(effective_value(base, key)))
            vec[index] = v
    flat.update(vectors)
    deep_merge(tree, unflatten(flat))


def _ints(raw: Any, where: str) -> list[int]:
    if not isinstance(raw, list) or not raw or not all(
            isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in raw):
        raise SweepError(f"{where}: expected a non-empty list of non-negative integers, got {raw!r}")
    return raw


def point_id(tree: Mapping[str, Any], controller: str) -> str:
    """A stable hash of everything a point's result depends on (its tree and controller)."""
    text = json.dumps({"tree": tree, "controller": controller}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_sweep(path: str | Path) -> Sweep:
    """Read, expand and validate a sweep file.

    Raises
    ------
    SweepError
        On anything that would stop a point: unknown keys, axis names that are not
        parameters, values outside their range, points the loader rejects.
    FileNotFoundError
        When the sweep file, the scenario or a parameter file does not exist.

    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no sweep file {path}")
    try:
        doc = parse_yaml(path.read_text())  # reads 2.0e5 as a number, as the config files
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise SweepError(f"{path.name}: not valid YAML{at}: {getattr(exc, 'problem', None) or exc}") from None
    if not isinstance(doc, Mapping):
        raise SweepError(f"{path.name}: expected a mapping")
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        raise SweepError(f"{path.name}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_TOP_KEYS))})")
    if "scenario" not in doc:
        raise SweepError(f"{path.name}: missing key 'scenario'")
    known = known_parameters()
    scen = doc["scenario"]
    scen_file = path.parent / scen if str(scen).endswith((".yaml", ".yml")) else scen
    if not str(scen).endswith((".yaml", ".yml")):
        scenario_path(scen)  # raises FileNotFoundError listing the known names
    files = [path.parent / f for f in doc.get("params_files") or []]
    for f in files:
        if not f.exists():
            raise FileNotFoundError(f"{path.name}: no parameter file {f}")
    try:
        base_tree = loader.read([*default_files(scen_file), *files]).tree
    except ConfigError as exc:
        raise SweepError(f"{path.name}: {exc}") from None
    controllers = doc.get("controllers", ["passive"])
    if not isinstance(controllers, list) or not controllers or any(c not in CONTROLLERS for c in controllers):
        raise SweepError(f"{path.name}: controllers must be a list from {{{', '.join(CONTROLLERS)}}}, "
                         f"got {controllers!r}")
    seeds = _ints(doc["seeds"], f"{path.name}: seeds") if "seeds" in doc else [None]
    op_seeds = (_ints(doc["operator_seeds"], f"{path.name}: operator_seeds")
                if "operator_seeds" in doc else [None])
    common = dict(_parse_overrides(doc.get("set") or {}, known, f"{path.name}: set"))
    if "duration" in doc:
        common["loop.duration"] = _check_value(known["loop.duration"], doc["duration"],
                                                       f"{path.name}: duration")
    if "blocks" in doc:
        if "axes" in doc or "sampling" in doc:
            raise SweepError(f"{path.name}: give axes/sampling either at the top or in blocks, not both")
        blocks = doc["blocks"]
        if not isinstance(blocks, list) or not blocks:
            raise SweepError(f"{path.name}: blocks must be a non-empty list")
    else:
        blocks = [{"name": "main", "axes": doc.get("axes") or {}, "sampling": doc.get("sampling")}]

    axis_columns: list[str] = []
    points: list[Point] = []
    for bi, blk in enumerate(blocks):
        seen: set[str] = set()  # a run in two blocks is a row of each (and runs once)
        if not isinstance(blk, Mapping):
            raise SweepError(f"{path.name}: block {bi} must be a mapping")
        bname = str(blk.get("name", f"block{bi}"))
        where = f"{path.name}: block {bname}" if "blocks" in doc else path.name
        bad = sorted(set(blk) - _BLOCK_KEYS)
        if bad:
            raise SweepError(f"{where}: unknown key {bad[0]!r} (known: {', '.join(sorted(_BLOCK_KEYS))})")
        raw_axes = blk.get("axes") or {}
        if not isinstance(raw_axes, Mapping):
            raise SweepError(f"{where}: axes must be a mapping of names to axis specs")
        axes = [_parse_axis(str(n), a, known, where) for n, a in raw_axes.items()]
        for a in axes:
            if a.column not in axis_columns:
                axis_columns.append(a.column)
        block_set = {**common, **_parse_overrides(blk.get("set") or {}, known, f"{where}: set")}
        draws = _samples(axes, blk.get("sampling"), where)
        grid_axes = [a for a in axes if not a.sampled]
        grid = list(itertools.product(*[a.values for a in grid_axes])) if grid_axes else [()]
        # the base of scale factors: the block's configuration before its axes
        base_run = _validate(_merged(base_tree, block_set, None), where, {})
        for ctrl, seed, op_seed, combo, draw in itertools.product(controllers, seeds, op_seeds, grid, draws):
            overrides = dict(block_set)
            labels: dict[str, Any] = {}
            for a, v in zip(grid_axes, combo, strict=True):
                labels[a.column] = v
                if a.kind == "cases":
                    overrides.update(a.cases[v])
                elif a.kind == "scale":
                    overrides[a.name] = {"scale": v}
                    for other, e in a.linked.items():
                        overrides[other] = {"scale": v ** e}
                else:
                    overrides[a.name] = v
            for a in axes:
                if a.sampled:
                    base_name, index = _split_index(a.name)
                    v = _cast(_element_spec(known[base_name], index is not None), draw[a.name])
                    labels[a.column] = v
                    overrides[a.name] = v
            if seed is not None:
                overrides["scenario.sim.seed"] = seed
            if op_seed is not None:
                overrides["scenario.operator.profile.seed"] = op_seed
            tree = _merged(base_tree, overrides, base_run)
            run = _validate(tree, where, labels)
            pid = point_id(tree, ctrl)
            if pid in seen:
                continue  # the same run twice in a block (an axis that changes nothing)
            seen.add(pid)
            points.append(Point(pid, bname, ctrl, run.scenario.sim.seed, run.scenario.operator.profile.seed
                                if op_seed is not None else None, labels, tree))
    return Sweep(str(doc.get("name", path.stem)), str(doc.get("description", "")), path,
                 axis_columns, points)


def _merged(base_tree: Mapping[str, Any], overrides: Mapping[str, Any], base_run: RunConfig | None
            ) -> dict[str, Any]:
    tree = copy.deepcopy(dict(base_tree))
    if overrides:
        if base_run is None:  # scale factors need the base; the block set has none of them
            base_run = loader.load(base=tree)
        _apply(tree, overrides, base_run)
    return tree


def _validate(tree: dict[str, Any], where: str, labels: Mapping[str, Any]) -> RunConfig:
    try:
        return loader.load(base=tree)
    except ConfigError as exc:
        at = ", ".join(f"{k} = {v!r}" for k, v in labels.items())
        raise SweepError(f"{where}: {'point ' + at + ': ' if at else ''}{exc}") from None


def resolve_sweep(name_or_path: str | Path) -> Path:
    """A sweep file from a path, or a name under ``config/sweeps/``."""
    p = Path(name_or_path)
    if p.exists():
        return p
    cand = config_dir() / "sweeps" / f"{name_or_path}.yaml"
    return cand if cand.exists() else p
