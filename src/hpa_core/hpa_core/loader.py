"""The one path from parameter files and overrides to the validated configuration.

Every tool and node loads its configuration here: ``hpa-sim``, ``hpa-sweep``, ``hpa-report``,
``hpa-replay-check``, the launch file and the nodes (through
:class:`hpa_ros.parameters.NodeParameters`, which hands its ``--params-file`` and ``-p``
arguments to :func:`read`). In order:

1. **merge**: ROS 2 parameter files (``/**: ros__parameters: {...}``; with ``node`` only the
   sections that apply to that node, else all of them, ``/**`` first), later files winning,
   then the overrides (``-p name:=value``). The origin of every value (its file, or ``-p``)
   is kept.
2. **check every value**: each dotted name must be a parameter of a known section and its
   value of the right type and inside its range (:meth:`hpa_core.params.ParamSpec.check`);
   otherwise :class:`~hpa_core.params.ConfigError` names the parameter and its origin.
3. **build**: :meth:`Parameters.section` validates one section into its frozen schema
   object (required keys, cross-field checks), :meth:`Parameters.run` the whole run
   (:class:`RunConfig`, where ``controller.kind`` is resolved).

Known sections are the physics schema of the core (:data:`CORE_SECTIONS`: rig, controller,
scenario, guidance) and those other packages register under the entry-point group
``hpa.parameters`` (the nodes' own settings, :mod:`hpa_ros.schema`), so that one parameter
file serves the simulator and the nodes and a typo is caught by both.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import functools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .config import ControllerParams, LoopParams, RigConfig, ScenarioConfig, deep_merge
from .guidance_config import GuidanceParams
from .params import ConfigError, ParamSpec, build, flatten, iter_specs, unflatten
from .ros_yaml import parse_yaml

__all__ = ["Section", "CORE_SECTIONS", "MOVED", "migrate", "ENTRY_POINT_GROUP", "sections", "known_specs",
           "Parameters", "RunConfig", "read", "load", "parse_override", "read_ros_params",
           "build_section", "OVERRIDE"]

ENTRY_POINT_GROUP = "hpa.parameters"
OVERRIDE = "-p"
"""The origin named for a value given on the command line."""


@dataclass(frozen=True)
class Section:
    """One schema class mounted at a dotted prefix.

    Attributes
    ----------
    key : str
        Name the section is looked up by (``"rig"``, ``"timing"`` ...).
    cls : type
        Schema dataclass (fields declared with :func:`hpa_core.params.param`).
    prefix : str
        Dotted prefix including the trailing dot (``"scenario."``), or ``""``. Several
        sections may share a prefix (``controller.``: the gains and the node's watchdog);
        each takes the keys that are its fields.
    title : str
        Heading in ``docs/parameters.md``.
    node : bool
        A setting of the ROS nodes only (the offline simulator accepts and ignores it).

    """

    key: str
    cls: type
    prefix: str = ""
    title: str = ""
    node: bool = False

    def specs(self) -> list[ParamSpec]:
        """Every leaf parameter of the section."""
        return list(iter_specs(self.cls, self.prefix))


CORE_SECTIONS: tuple[Section, ...] = (
    Section("rig", RigConfig, "", "Rig (`config/rig.yaml`)"),
    Section("controller", ControllerParams, "controller.", "Controller (`config/controller.yaml`)"),
    Section("loop", LoopParams, "loop.", "Loop (`loop.*`, every node and tool)"),
    Section("scenario", ScenarioConfig, "scenario.",
            "Simulated world (`config/scenarios/*.yaml`: the simulated rig and hpa-sim only)"),
    Section("guidance", GuidanceParams, "guidance.", "Guidance (`config/guidance.yaml`)"),
)


@functools.cache
def _registered() -> tuple[Section, ...]:
    from importlib.metadata import entry_points

    out: list[Section] = []
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        out.extend(ep.load()())
    return tuple(out)


def sections() -> tuple[Section, ...]:
    """The core's sections, then those registered under :data:`ENTRY_POINT_GROUP`."""
    return (*CORE_SECTIONS, *_registered())


def _section(key: str) -> Section:
    for s in sections():
        if s.key == key:
            return s
    raise KeyError(f"no parameter section {key!r}")


@functools.cache
def known_specs() -> dict[str, ParamSpec]:
    """Every dotted parameter name of every known section, with its spec."""
    return {s.name: s for sec in sections() for s in sec.specs()}


# ------------------------------------------------------------------------------ files ----
def _node_pattern(key: str) -> re.Pattern[str]:
    """Rcl's node-name matching: ``**`` any namespaces, ``*`` one name token."""
    tokens = key.strip("/").split("/")
    return re.compile("/".join(".*" if t == "**" else "[^/]+" if t == "*" else re.escape(t)
                               for t in tokens) + "$")


def _applies(key: str, node: str | None) -> bool:
    if node is None or key == "/**":
        return True
    return bool(_node_pattern(key).match(node.strip("/")))


def read_ros_params(path: str | Path, node: str | None = None) -> dict[str, Any]:
    """The ``ros__parameters`` of a ROS 2 parameter file, merged (``/**`` first).

    Parameters
    ----------
    path : path-like
        The file.
    node : str, optional
        Fully qualified node name (``/hpa/plant``): only the sections that apply to it
        (``/**``, ``/hpa/plant``, ``/**/plant`` ...); default every section.

    """
    path = Path(path)
    try:
        doc = parse_yaml(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), f"not valid YAML: {exc}") from exc
    except OSError as exc:
        raise ConfigError(str(path), f"cannot read the parameter file: {exc.strerror}") from exc
    if not isinstance(doc, Mapping):
        raise ConfigError(str(path), "expected a mapping of node names to ros__parameters")
    merged: dict[str, Any] = {}
    for key in sorted(doc, key=lambda k: k != "/**"):
        section = doc[key]
        if not isinstance(section, Mapping) or not isinstance(section.get("ros__parameters"),
                                                              (Mapping, type(None))):
            raise ConfigError(f"{path}:{key}", "expected a 'ros__parameters' mapping")
        if _applies(str(key), node):
            deep_merge(merged, section["ros__parameters"] or {})
    return merged


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``name:=value`` (the value as ROS YAML: ``7.5``, ``[1, 2]``, ``true``).

    Raises
    ------
    ConfigError
        Without ``:=`` or a name.

    """
    name, sep, value = text.partition(":=")
    if not sep or not name.strip():
        raise ConfigError(text, "expected name:=value")
    try:
        return name.strip(), parse_yaml(value)
    except yaml.YAMLError:
        return name.strip(), value  # not YAML: a plain string, which the schema then rejects


# ------------------------------------------------------------------------- the tree ------
def _fields(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def _subtree(tree: Mapping[str, Any], prefix: str) -> Any:
    node: Any = tree
    for part in prefix.rstrip(".").split(".") if prefix else ():
        node = node.get(part) if isinstance(node, Mapping) else None
    return node


def _with_origin(exc: ConfigError, origins: Mapping[str, str]) -> ConfigError:
    src = origins.get(exc.name)
    if src is None or exc.source is not None:
        return exc
    return ConfigError(exc.name, exc.reason, source=src)


def build_section(section: Section, tree: Mapping[str, Any],
                  origins: Mapping[str, str] | None = None) -> Any:
    """Validate ``section``'s keys of the nested ``tree`` into its schema object.

    Raises
    ------
    ConfigError
        Naming the parameter and, when ``origins`` knows it, the file (or ``-p``) it came from.

    """
    sub = _subtree(tree, section.prefix)
    if sub is not None and not isinstance(sub, Mapping):
        raise _with_origin(ConfigError(section.prefix.rstrip("."),
                                       f"expected a mapping, got {sub!r}"), origins or {})
    names = _fields(section.cls)
    data = {k: v for k, v in (sub or {}).items() if k in names}
    try:
        return build(section.cls, data, section.prefix)
    except ConfigError as exc:
        raise _with_origin(exc, origins or {}) from None


@dataclass(frozen=True)
class RunConfig:
    """Validated configuration of one run.

    Attributes
    ----------
    rig, loop, controller : schema objects
    scenario : ScenarioConfig
        The simulated world; the defaults where a node builds the run without one (the
        controller and guidance read no scenario).
    tree : dict
        The merged nested parameter tree it was built from.
    guidance : GuidanceParams or None
        When the tree has a ``guidance`` section.

    """

    rig: RigConfig
    loop: LoopParams
    controller: ControllerParams
    scenario: ScenarioConfig = dataclasses.field(default_factory=ScenarioConfig)
    tree: dict[str, Any] = dataclasses.field(default_factory=dict)
    guidance: GuidanceParams | None = None

    @property
    def kind(self) -> str:
        """The effective controller: ``controller.kind``, or ``loop.controller``.

        The one place ``controller.kind: loop`` is resolved.
        """
        k = self.controller.kind
        return self.loop.controller if k == "loop" else k


class Parameters:
    """A merged parameter tree whose every value is a known parameter of the right type.

    Built by :func:`read`. Attributes: ``tree`` (nested), ``origins`` (dotted name to the
    file or ``-p`` that set it).
    """

    def __init__(self, tree: dict[str, Any], origins: dict[str, str]):
        self.tree = tree
        self.origins = origins

    def section(self, key: str) -> Any:
        """Validate one section (``"rig"``, ``"scenario"``, ``"timing"`` ...)."""
        return build_section(_section(key), self.tree, self.origins)

    def run(self) -> RunConfig:
        """Rig, loop, scenario, controller and (when given) guidance of one run."""
        guidance = self.section("guidance") if "guidance" in self.tree else None
        return RunConfig(self.section("rig"), self.section("loop"), self.section("controller"),
                         self.section("scenario"), copy.deepcopy(self.tree), guidance)


#: Parameters that moved (old dotted name -> new one). A file or ``-p`` that still uses an
#: old name is refused with the new one named; :func:`migrate` renames them in parameters
#: recorded by an older version (a bag's node parameters), so that old bags still replay.
MOVED: dict[str, str] = {"scenario.sim." + old: "loop." + new for old, new in (
    ("control_rate", "rate"), ("duration", "duration"), ("controller", "controller"),
    ("guidance", "guidance"))}
#: Choice values that were renamed: (parameter, old value) -> new value
RENAMED_VALUES: dict[tuple[str, str], str] = {("controller.kind", "scenario"): "loop"}


def migrate(tree: Mapping[str, Any]) -> dict[str, Any]:
    """A nested parameter tree with the :data:`MOVED` names and renamed values made current.

    A name that is there in both forms keeps the current one.
    """
    flat = flatten(tree)
    for old, new in MOVED.items():
        if old in flat:
            value = flat.pop(old)
            flat.setdefault(new, value)
    for (name, old), new in RENAMED_VALUES.items():
        if flat.get(name) == old:
            flat[name] = new
    return unflatten(flat)


def _check_leaves(flat: Mapping[str, Any], origins: Mapping[str, str],
                  known: Mapping[str, ParamSpec]) -> None:
    for name, value in flat.items():
        spec = known.get(name)
        src = origins.get(name)
        if spec is None:
            if name in MOVED:
                raise ConfigError(name, f"moved: it is now {MOVED[name]} (docs/parameters.md)",
                                  source=src)
            close = difflib.get_close_matches(name, list(known), n=1)
            hint = f"did you mean {close[0]}?" if close else "see docs/parameters.md"
            raise ConfigError(name, f"unknown parameter ({hint})", source=src)
        new = RENAMED_VALUES.get((name, value)) if isinstance(value, str) else None
        if new is not None:
            raise ConfigError(name, f"{value!r} was renamed {new!r}", source=src)
        try:
            spec.check(value)
        except ConfigError as exc:
            raise ConfigError(exc.name, exc.reason, source=src) from None


def read(files: Iterable[str | Path] = (),
         overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = (), *,
         base: Mapping[str, Any] | None = None, base_source: str | None = None,
         node: str | None = None, override_source: str = OVERRIDE) -> Parameters:
    """Merge parameter files and overrides and check every value (steps 1 and 2).

    Parameters
    ----------
    files : iterable of path-like
        ROS 2 parameter files, later ones winning.
    overrides : mapping or iterable of (name, value)
        Dotted names to values, merged last (``{"controller.rho": 5.0}``).
    base : mapping, optional
        A nested tree merged first (a sweep point, recorded node parameters).
    base_source : str, optional
        The origin named for ``base``'s values.
    node : str, optional
        Fully qualified node name: only the file sections that apply to it.
    override_source : str
        The origin named for the overrides (``-p``).

    Returns
    -------
    params : Parameters
        The checked tree and the origin of each value.

    Raises
    ------
    ConfigError
        A file that cannot be read, an unknown name or a wrong value, naming the parameter
        and its origin.

    """
    tree: dict[str, Any] = {}
    origins: dict[str, str] = {}

    def merge(part: Mapping[str, Any], source: str | None) -> None:
        deep_merge(tree, part)
        if source is not None:
            origins.update(dict.fromkeys(flatten(part), source))

    if base:
        merge(copy.deepcopy(dict(base)), base_source)
    for f in files:
        merge(read_ros_params(f, node), str(f))
    items = overrides.items() if isinstance(overrides, Mapping) else overrides
    for name, value in items:
        merge(unflatten({name: value}), override_source)
    _check_leaves(flatten(tree), origins, known_specs())
    return Parameters(tree, origins)


def load(files: Sequence[str | Path] = (),
         overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = (), **kwargs: Any) -> RunConfig:
    """:func:`read` then :meth:`Parameters.run`: the validated run (see :func:`read`)."""
    return read(files, overrides, **kwargs).run()
