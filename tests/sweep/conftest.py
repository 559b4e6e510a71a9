"""Helpers of the sweep tests: the shipped small sweep, tables compared without wall times."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from hpa_core.config import config_dir

SMALL = config_dir() / "sweeps" / "small.yaml"
BIN = Path(sys.executable).parent


def run_tool(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run an installed console script of the venv and capture its output."""
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, env=env)


def write_sweep(path: Path, text: str) -> Path:
    """A sweep file from indented text."""
    path.write_text(textwrap.dedent(text))
    return path


def table(path: Path) -> dict[str, list]:
    """Columns of a table, without the wall time (the only engine-dependent column)."""
    from hpa_sweep.store import read_table

    cols, _ = read_table(path)
    cols.pop("wall_time_s")
    return cols


def same(a: dict[str, list], b: dict[str, list]) -> list[str]:
    """Columns that differ (NaN equals NaN); empty when the tables are identical."""
    bad = sorted(set(a) ^ set(b))
    for k in set(a) & set(b):
        for u, v in zip(a[k], b[k], strict=True):
            nan = isinstance(u, float) and isinstance(v, float) and math.isnan(u) and math.isnan(v)
            if not (u == v or nan):
                bad.append(k)
                break
        if len(a[k]) != len(b[k]):
            bad.append(k)
    return bad


@pytest.fixture(scope="session")
def small_serial(tmp_path_factory) -> Path:
    """The shipped small sweep, run serially: the reference table."""
    out = tmp_path_factory.mktemp("small_serial")
    from hpa_sweep.cli import main

    assert main([str(SMALL), "-o", str(out), "--serial", "--json", "--csv"]) == 0
    return out
