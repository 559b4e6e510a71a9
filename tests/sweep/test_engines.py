"""The same sweep gives identical tables serially, on the process pool and on Dask, and its
rows carry exactly what ``hpa-sim --json`` reports for the same configuration."""

from __future__ import annotations

import json

import pytest
from hpa_sweep.cli import main
from hpa_sweep.spec import load_sweep
from hpa_tools.sim_cli import sim_main

from .conftest import SMALL, same, table


def test_small_sweep_shape(small_serial):
    sweep = load_sweep(SMALL)
    t = table(small_serial / "table.parquet")
    assert len(t["point"]) == len(sweep.points) == 8
    assert set(t["controller"]) == {"passive", "baseline"}
    assert set(t["status"]) == {"ok"}
    assert sorted(set(t["transformer.tau:scale"])) == [1.0, 2.0]
    assert (small_serial / "table.csv").stat().st_size > 1000


def test_pool_gives_the_serial_table(small_serial, tmp_path):
    assert main([str(SMALL), "-o", str(tmp_path), "--jobs", "2", "--json"]) == 0
    assert same(table(tmp_path / "table.parquet"), table(small_serial / "table.parquet")) == []


def test_dask_local_cluster_gives_the_serial_table(small_serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=50) as cluster:
        assert main([str(SMALL), "-o", str(tmp_path), "--scheduler", cluster.scheduler_address,
                     "--json"]) == 0
    assert same(table(tmp_path / "table.parquet"), table(small_serial / "table.parquet")) == []


def test_row_is_the_hpa_sim_summary(small_serial, capsys):
    # point rho = 7, tau x 1, seed 1, passive is amplify_sine as shipped, 0.5 s
    assert sim_main(["amplify_sine", "--duration", "0.5", "--controller", "passive", "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    t = table(small_serial / "table.parquet")
    i = next(i for i in range(len(t["point"])) if t["controller"][i] == "passive"
             and t["controller.rho"][i] == 7.0 and t["transformer.tau:scale"][i] == 1.0)
    for key, v in sim.items():
        if key in ("scenario", "controller", "wall_time_s", "real_time_factor"):
            continue
        assert key in t, f"hpa-sim --json reports {key}, the sweep table does not"
        assert t[key][i] == v, key


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    assert main([str(SMALL), "-o", str(tmp_path), "--scheduler", "tcp://127.0.0.1:9", "--json"]) == 3
    err = capsys.readouterr().err.strip()
    assert err.startswith("hpa-sweep: cannot reach the Dask scheduler") and "\n" not in err
