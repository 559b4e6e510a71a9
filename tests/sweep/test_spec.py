"""Sweep files expand into the points they describe, through the shared config loader."""

from __future__ import annotations

import numpy as np
import pytest
from hpa_core.config import config_dir
from hpa_core.loader import load
from hpa_core.setup_run import load_run
from hpa_sweep.spec import load_sweep

from .conftest import SMALL, write_sweep


def test_small_sweep_points(amplify_run):
    s = load_sweep(SMALL)
    assert s.axis_columns == ["controller.rho", "transformer.tau:scale"]
    assert len({p.id for p in s.points}) == 8
    tau0 = amplify_run.rig.transformer.tau
    for p in s.points:
        run = load(base=p.tree)
        assert run.controller.rho == p.axes["controller.rho"]
        assert run.rig.transformer.tau == pytest.approx(tau0 * p.axes["transformer.tau:scale"], rel=1e-12)
        assert run.loop.duration == 0.5 and run.scenario.sim.seed == 1


def test_grid_lhs_elements_cases_and_seeds(tmp_path):
    f = write_sweep(tmp_path / "s.yaml", """\
        scenario: amplify_sine
        controllers: [passive]
        seeds: [3, 4]
        operator_seeds: [7]
        set: {scenario.sim.sensor_delay: 1}
        axes:
          "controller.M_v[3]": {linspace: [6.0, 18.0, 3]}
          controller.model_error.flow_gain: {range: [0.8, 1.2]}
          valve.omega_n: {logspace: [300.0, 3000.0, 2]}
          c: {cases: {fast: {}, slow: {transformer.tau: {scale: 2.0}}}}
        sampling: {method: lhs, samples: 5, seed: 11}
    """)
    s = load_sweep(f)
    assert len(s.points) == 2 * 3 * 2 * 2 * 5
    base = load_run("amplify_sine")
    for p in s.points:
        run = load(base=p.tree)
        assert run.controller.M_v == (*base.controller.M_v[:3], p.axes["controller.M_v[3]"])  # one element
        assert run.controller.model_error.flow_gain == p.axes["controller.model_error.flow_gain"]
        assert run.rig.valve.omega_n == p.axes["valve.omega_n"]
        slow = p.axes["c"] == "slow"
        assert run.rig.transformer.tau == pytest.approx(base.rig.transformer.tau * (2.0 if slow else 1.0))
        assert run.scenario.sim.sensor_delay == 1 and run.scenario.operator.profile.seed == 7
        assert (p.seed, p.operator_seed) == (run.scenario.sim.seed, 7) and p.seed in (3, 4)
    # Latin hypercube: each of the 5 strata of [0.8, 1.2] holds exactly one of the 5 draws
    draws = sorted({p.axes["controller.model_error.flow_gain"] for p in s.points})
    assert len(draws) == 5
    strata = np.floor((np.array(draws) - 0.8) / 0.4 * 5).astype(int)
    assert sorted(strata) == [0, 1, 2, 3, 4]
    # the same file gives the same points (ids and draws): resumable
    assert [p.id for p in load_sweep(f).points] == [p.id for p in s.points]


def test_point_id_follows_the_configuration(tmp_path):
    axes = "axes: {controller.rho: {values: [3.0, 7.0]}}\n"
    f = write_sweep(tmp_path / "s.yaml", "scenario: amplify_sine\n" + axes)
    a = load_sweep(f).points
    write_sweep(tmp_path / "s.yaml", "scenario: amplify_sine\nduration: 1.0\n" + axes)
    b = load_sweep(f).points
    assert len({p.id for p in a} | {p.id for p in b}) == 4  # a changed value is a new point


def test_random_sampling_is_seeded(tmp_path):
    text = ("scenario: amplify_sine\naxes: {{controller.rho: {{range: [1.0, 9.0]}}}}\n"
            "sampling: {{method: random, samples: 4, seed: {}}}\n")
    def draws(name, seed):
        sweep = load_sweep(write_sweep(tmp_path / name, text.format(seed)))
        return [p.axes["controller.rho"] for p in sweep.points]

    one, two, other = draws("a.yaml", 1), draws("b.yaml", 1), draws("c.yaml", 2)
    assert one == two != other and all(1.0 <= v <= 9.0 for v in one)


@pytest.mark.parametrize("path", sorted((config_dir() / "sweeps").glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_sweep_files_are_valid(path):
    s = load_sweep(path)
    assert s.name == path.stem and s.points
    assert len({(p.block, p.id) for p in s.points}) == len(s.points)


def test_scale_axis_moves_linked_parameters(tmp_path, amplify_run):
    # a plant transformer f times slower whose controller keeps the nominal device model
    f = write_sweep(tmp_path / "s.yaml", """\
        scenario: amplify_sine
        axes:
          transformer.tau: {scale: [0.5, 2.0], with: {controller.model_error.transformer_lag: -1}}
    """)
    from hpa_core.setup_run import controller_model

    tau = amplify_run.rig.transformer.tau
    for p in load_sweep(f).points:
        k = p.axes["transformer.tau:scale"]
        run = load(base=p.tree)
        assert run.rig.transformer.tau == pytest.approx(k * tau)
        assert run.controller.model_error.transformer_lag == pytest.approx(1 / k)
        assert controller_model(run.rig, run.controller.model_error).transformer.tau == pytest.approx(tau)
