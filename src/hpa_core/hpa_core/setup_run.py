"""Assemble a closed-loop run from configuration files: the one place that maps config to objects.

Used by ``hpa-sim``, the benchmarks, the tests and the nodes' lock-step reference.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import (
    ControllerParams,
    RigConfig,
    ScenarioConfig,
    config_dir,
    controller_from_tree,
    load_tree,
    rig_from_tree,
    scenario_from_tree,
)
from .controller import DirectForceController, VirtualCoordinationController


@dataclass(frozen=True)
class RunConfig:
    """Validated configuration of one run."""

    rig: RigConfig
    scenario: ScenarioConfig
    controller: ControllerParams
    tree: dict[str, Any]


def scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file from a path, or a name under ``config/scenarios/``."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    cand = config_dir() / "scenarios" / f"{name_or_path}.yaml"
    if cand.exists():
        return cand
    names = sorted(f.stem for f in (config_dir() / "scenarios").glob("*.yaml"))
    raise FileNotFoundError(f"no scenario {name_or_path!r}; known: {', '.join(names)}")


def default_files(scenario: str | Path) -> list[Path]:
    """rig.yaml, controller.yaml, guidance.yaml (if present) and the scenario file."""
    c = config_dir()
    files = [c / "rig.yaml", c / "controller.yaml"]
    if (c / "guidance.yaml").exists():
        files.append(c / "guidance.yaml")
    files.append(scenario_path(scenario))
    return files


def load_run(scenario: str | Path, extra: Sequence[str | Path] = ()) -> RunConfig:
    """Load and validate rig, controller and scenario (extra files override)."""
    tree = load_tree([*default_files(scenario), *extra])
    return RunConfig(rig_from_tree(tree), scenario_from_tree(tree), controller_from_tree(tree), tree)


def controller_kind(controller: ControllerParams, scenario: ScenarioConfig) -> str:
    """The effective controller: ``controller.kind``, or ``scenario.sim.controller``."""
    return scenario.sim.controller if controller.kind == "scenario" else controller.kind


def make_controller(run: RunConfig, kind: str | None = None, model: RigConfig | None = None,
                    compute_storage: bool = True) -> Any:
    """The controller named by ``kind`` (default :func:`controller_kind`), or None."""
    kind = kind or controller_kind(run.controller, run.scenario)
    dt = 1.0 / run.scenario.sim.control_rate
    model = model or run.rig
    if kind == "passive":
        return VirtualCoordinationController(run.controller, model, dt, compute_storage)
    if kind == "baseline":
        return DirectForceController(run.controller, model, dt, compute_storage)
    if kind == "none":
        return None
    raise ValueError(f"unknown controller kind {kind!r}")


def make_guidance(run: RunConfig) -> Any:
    """The guidance object when ``scenario.sim.guidance`` is true, else None."""
    if not run.scenario.sim.guidance:
        return None
    from .guidance import Guidance
    from .guidance_config import guidance_from_tree

    dt = 1.0 / run.scenario.sim.control_rate
    return Guidance(guidance_from_tree(run.tree), run.rig, run.controller, dt)
