"""The configuration of a recorded run: from the bag's node parameters or the scenario files.

``hpa-report`` and ``hpa-replay-check`` need the rig model, the controller gains and kind,
the scenario (control rate, guidance on/off), the guidance field and ``timing.mode`` of the
run. :func:`resolve` assembles them, in this order (later steps override earlier ones):

1. **recorded parameters** (default): the parameters ``hpa-record`` stored in the bag
   (:mod:`hpa_analysis.node_params`): the plant's, then the controller's (its rig *model*, gains,
   ``controller.kind``, scenario, ``timing.*``), then ``guidance.*`` of the guidance node;
   **or**, with ``scenario=NAME`` (``--scenario``), or when the bag holds no parameters, the
   workspace files ``config/rig.yaml config/controller.yaml [config/guidance.yaml]
   config/scenarios/NAME.yaml`` exactly as ``scripts/run_suite.sh`` passes them;
2. ``params_files`` (``--params-file``, repeatable): ROS parameter files merged on top;
3. ``overrides`` (``-p name:=value``, repeatable, values parsed as ROS YAML), e.g. the
   ``-p loop.duration:=2.0`` the run was started with, or a deliberately perturbed
   gain.

All three go through the core's loader (:func:`hpa_core.loader.read`), as in every tool: an
unknown name or a value of the wrong type stops with a :class:`ConfigError` naming it and its
file (or ``-p``).

``timing.mode`` comes from the parameters; when they do not say it, it is detected from the
stamps (lock-step stamps are exactly ``round(k / control_rate · 1e9)`` ns from 0).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hpa_core.config import deep_merge
from hpa_core.params import ConfigError
from hpa_core.setup_run import RunConfig, default_files

from hpa_core import loader

from .node_params import bag_parameters

__all__ = ["ResolvedRun", "resolve", "controller_params_yaml"]
PLANT, CONTROLLER, GUIDANCE = "plant", "controller", "guidance"


@dataclass
class ResolvedRun:
    """A run's configuration.

    Attributes
    ----------
    run : hpa_core.setup_run.RunConfig
        Rig (the controller's model), scenario, controller gains, guidance, merged tree.
    mode : str or None
        ``lockstep`` / ``realtime`` when the parameters say it, else None (see
        :func:`detect_mode`).
    source : str
        Human-readable origin of the configuration.
    tree : dict
        The merged nested parameter tree (including ``timing``, ``controller.kind``).
    notes : list of str
        Warnings met while resolving.

    """

    run: RunConfig
    mode: str | None
    source: str
    tree: dict[str, Any]
    notes: list[str] = field(default_factory=list)

    @property
    def kind(self) -> str:
        """Effective controller kind (``passive``, ``baseline`` or ``none``)."""
        return self.run.kind

    @property
    def guidance(self) -> Any:
        """``GuidanceParams`` when the run has a ``guidance`` section, else None."""
        return self.run.guidance

    @property
    def control_rate(self) -> float:
        """Samples per second."""
        return float(self.run.loop.rate)

    @property
    def max_input_age(self) -> float:
        """``timing.max_input_age`` [s] (the node default 0.5 when not recorded)."""
        return float((self.tree.get("timing") or {}).get("max_input_age", 0.5))

    @property
    def guidance_loss_ns(self) -> int:
        """Guidance-loss window [ns]: ``timing.guidance_loss_periods`` (node default 10) × dt."""
        from hpa_ros.schema import TimingParams

        n = (self.tree.get("timing") or {}).get("guidance_loss_periods",
                                                TimingParams.guidance_loss_periods)
        return int(int(n) * 1e9 / self.control_rate)


def _find(recorded: Mapping[str, Any], short: str) -> Mapping[str, Any] | None:
    """The recorded parameters of the node ``.../<short>`` (``/hpa/controller``)."""
    for name in sorted(recorded):
        if name.rsplit("/", 1)[-1] == short:
            return recorded[name]
    return None


def _recorded_tree(recorded: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    tree: dict[str, Any] = {}
    plant, ctrl, guide = (_find(recorded, n) for n in (PLANT, CONTROLLER, GUIDANCE))
    if plant:
        deep_merge(tree, copy.deepcopy(dict(plant)))
        tree.pop("plant", None)
    if ctrl:
        deep_merge(tree, copy.deepcopy(dict(ctrl)))
    if guide and "guidance" in guide:
        tree["guidance"] = copy.deepcopy(guide["guidance"])
    if guide and not ctrl:
        deep_merge(tree, copy.deepcopy(dict(guide)))
    for key in ("use_sim_time", "start_type_description_service", "qos_overrides"):
        tree.pop(key, None)
    return loader.migrate(tree)  # a bag of an older version: its parameters' current names


def _no_parameters_reason(bag: str | Path | Any | None) -> str:
    """Why a bag gives no configuration, naming what it lacks."""
    held = ""
    if bag is not None:
        from hpa_bag.reader import BagReader

        try:
            reader = bag if isinstance(bag, BagReader) else BagReader(bag)
            count, topics = reader.message_count, sorted(reader.topics)
        except Exception:  # noqa: BLE001 - the reason is about parameters; the bag is read later
            count, topics = None, []
        if count == 0:
            return ("the bag holds no messages and no node parameters: nothing was recorded "
                    "(was hpa-record on the suite's ROS_DOMAIN_ID?)")
        if count is not None:
            held = f" (it holds {count} messages on {', '.join(topics)})"
    return (f"the bag holds no node parameters{held}: hpa-record stores them when it sees "
            "the /hpa nodes while recording (not with --no-node-params); pass --scenario "
            "NAME and the -p overrides the run used")


def resolve(bag: Any = None, *, scenario: str | Path | None = None,
            params_files: Sequence[str | Path] = (), overrides: Iterable[str] = (),
            use_bag_parameters: bool = True) -> ResolvedRun:
    """Assemble the configuration of a recorded run (see the module docstring).

    Parameters
    ----------
    bag : path-like or BagReader, optional
        The bag whose recorded parameters are used.
    scenario : str or path, optional
        Use the workspace files of this scenario instead of the recorded parameters.
    params_files : sequence of path-like
        Extra ROS parameter files.
    overrides : iterable of str
        ``name:=value`` overrides.
    use_bag_parameters : bool
        False ignores the recorded parameters.

    Returns
    -------
    ResolvedRun

    Raises
    ------
    ConfigError
        Invalid or missing configuration (no recorded parameters and no scenario).
    FileNotFoundError
        Unknown scenario or parameter file.

    """
    notes: list[str] = []
    recorded = bag_parameters(bag) if (bag is not None and use_bag_parameters) else {}
    base: dict[str, Any] = {}
    base_source = None
    files: list[str | Path] = []
    if scenario is not None:
        files = list(default_files(scenario))
        source = "scenario files " + " ".join(str(f) for f in files)
        if recorded:
            notes.append("--scenario given: the parameters recorded in the bag are ignored")
    elif recorded:
        base = _recorded_tree(recorded)
        base_source = "the parameters recorded in the bag"
        source = "parameters recorded in the bag (" + ", ".join(sorted(recorded)) + ")"
    else:
        raise ConfigError("scenario", _no_parameters_reason(bag))
    pairs = [loader.parse_override(text) for text in overrides]
    params = loader.read([*files, *params_files], pairs, base=base, base_source=base_source)
    for f in params_files:
        source += f" + {f}"
    for name, value in pairs:
        source += f" + {name}:={value!r}"
    run = params.run()
    if run.loop.guidance and run.guidance is None:
        notes.append("loop.guidance is true but no guidance.* parameters are known")
    tree = params.tree
    return ResolvedRun(run, (tree.get("timing") or {}).get("mode"), source, tree, notes)


def _drop_empty(tree: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in tree.items():
        if isinstance(v, Mapping):
            sub = _drop_empty(v)
            if sub:
                out[k] = sub
        elif isinstance(v, (list, tuple)) and len(v) == 0:
            continue  # rclpy cannot type an empty array; the node's default applies
        else:
            out[k] = list(v) if isinstance(v, tuple) else v
    return out


def add_config_arguments(p: Any) -> None:
    """Add the configuration and topic options shared by hpa-report and hpa-replay-check.

    ``--scenario``, ``--params-file`` and ``-p`` select the run's configuration (see
    :func:`resolve`); ``--namespace`` the recorded topics.
    """
    p.add_argument("--scenario", help="take the configuration from the workspace files of this "
                                      "scenario instead of the parameters recorded in the bag")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE",
                   help="extra ROS parameter file merged on top (repeatable)")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                   help="override one parameter, e.g. -p controller.rho:=7.5 (repeatable)")
    p.add_argument("--namespace", default="/hpa", help="namespace of the recorded topics")


def controller_params_yaml(resolved: ResolvedRun) -> str:
    """A ``/**`` ROS parameter file with every section of the run (for a replayed node)."""
    import yaml

    tree = _drop_empty(resolved.tree)
    for key in ("use_sim_time", "plant", "guidance_node"):
        tree.pop(key, None)
    return yaml.safe_dump({"/**": {"ros__parameters": tree}}, sort_keys=True,
                          default_flow_style=None, width=100)


def detect_mode(stamps_ns: Sequence[int], control_rate: float) -> str:
    """``lockstep`` if the sample stamps are exactly the lock-step grid from 0, else ``realtime``."""
    from hpa_ros.convert import sample_stamp_ns

    if not stamps_ns:
        return "lockstep"
    k0 = round(stamps_ns[0] * control_rate / 1e9)
    for i, ns in enumerate(stamps_ns[:50]):
        if ns != sample_stamp_ns(k0 + i, control_rate):
            return "realtime"
    return "lockstep"
