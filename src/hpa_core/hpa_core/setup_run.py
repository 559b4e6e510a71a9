"""Assemble a closed-loop run: the scenario's files, and the objects a validated run makes.

The configuration itself is loaded and validated by :mod:`hpa_core.loader`; here are the
workspace's default files of a scenario (:func:`default_files`, :func:`load_run`) and the
one place that maps a :class:`RunConfig` to the controller and guidance objects.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .config import ModelErrorParams, RigConfig, config_dir
from .control_loop import ControllerLike, GuidanceLike
from .controller import DirectForceController, VirtualCoordinationController
from .guidance_config import GuidanceParams
from .loader import RunConfig, load
from .params import ConfigError, as_dict, build

__all__ = ["RunConfig", "scenario_path", "default_files", "load_run", "controller_model",
           "make_controller", "make_guidance", "build_guidance"]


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


def load_run(scenario: str | Path, extra: Sequence[str | Path] = (),
             overrides: Mapping[str, Any] | None = None) -> RunConfig:
    """The run of a scenario: :func:`hpa_core.loader.load` of its :func:`default_files`.

    Parameters
    ----------
    scenario : str or Path
        Scenario name under ``config/scenarios/`` or a YAML path.
    extra : sequence of paths
        ROS parameter files merged after the defaults (later files win).
    overrides : mapping, optional
        Dotted parameter names to values (``{"controller.rho": 5.0}``), merged last.

    """
    return load([*default_files(scenario), *extra], overrides or {})


def controller_model(rig: RigConfig, error: ModelErrorParams) -> RigConfig:
    """The controller's model of ``rig``: ``controller.model_error`` applied to its values.

    ``inertia`` scales I_0 and m_x, ``bulk_modulus`` E_l and beta_const, ``volumes`` V_10 and
    V_m, ``flow_gain`` A_1 and D_m, ``transformer_lag`` the transformer's tau and
    ``valve_bandwidth`` the valve's omega_n. The result is validated like any rig.
    """
    if error.is_exact():
        return rig
    e = error
    arm = dc.replace(rig.arm, I_0=rig.arm.I_0 * e.inertia, m_x=rig.arm.m_x * e.inertia)
    fluid = dc.replace(rig.fluid, E_l=rig.fluid.E_l * e.bulk_modulus,
                       beta_const=rig.fluid.beta_const * e.bulk_modulus)
    cyl = dc.replace(rig.cylinder, V_10=rig.cylinder.V_10 * e.volumes,
                     A_1=rig.cylinder.A_1 * e.flow_gain)
    mot = dc.replace(rig.motor, V_m=rig.motor.V_m * e.volumes, D_m=rig.motor.D_m * e.flow_gain)
    tr = dc.replace(rig.transformer, tau=rig.transformer.tau * e.transformer_lag)
    valve = dc.replace(rig.valve, omega_n=rig.valve.omega_n * e.valve_bandwidth)
    model = dc.replace(rig, arm=arm, fluid=fluid, cylinder=cyl, motor=mot, transformer=tr, valve=valve)
    try:  # e.g. a flow gain below 1 can make A_1 smaller than A_2
        build(RigConfig, as_dict(model))
    except ConfigError as exc:
        raise ConfigError("controller.model_error", f"gives an invalid controller model: {exc}") from exc
    return model


def make_controller(run: RunConfig, kind: str | None = None, model: RigConfig | None = None,
                    compute_storage: bool = True) -> ControllerLike | None:
    """The controller named by ``kind`` (default the run's, :attr:`RunConfig.kind`), or None.

    Its model of the rig is ``model``, by default :func:`controller_model` of the run's rig.
    """
    kind = kind or run.kind
    dt = run.loop.dt
    model = model or controller_model(run.rig, run.controller.model_error)
    if kind == "passive":
        return VirtualCoordinationController(run.controller, model, dt, compute_storage)
    if kind == "baseline":
        return DirectForceController(run.controller, model, dt, compute_storage)
    if kind == "none":
        return None
    raise ValueError(f"unknown controller kind {kind!r}")


def make_guidance(run: RunConfig) -> GuidanceLike | None:
    """The guidance object when ``loop.guidance`` is true, else None."""
    if not run.loop.guidance:
        return None
    if run.guidance is None:
        raise ConfigError("guidance", "loop.guidance is true but no guidance.* "
                                      "parameters are given (config/guidance.yaml)")
    return build_guidance(run.guidance, run)


def build_guidance(params: GuidanceParams, run: RunConfig) -> GuidanceLike:
    """The guidance of ``params`` on the run's rig, controller gains and control rate.

    Parameters
    ----------
    params : GuidanceParams
        Field, flywheel and obstacles (validated).
    run : RunConfig
        Rig (its arm), controller gains (M_v, ρ for the locked system) and loop (rate).

    Returns
    -------
    GuidanceLike
        A fresh guidance (flywheel at its initial state).

    """
    from .guidance import Guidance

    return Guidance(params, run.rig, run.controller, run.loop.dt)
