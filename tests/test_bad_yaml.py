"""Every offline tool reads YAML as the nodes do, and refuses bad numbers on its command line.

An alias bomb (nine aliases of nine aliases ..., 10^9 strings from 402 bytes) given to each
tool, as a parameter file, a scenario, a sweep spec or a bag's metadata.yaml, ends in one
line naming the alias and exit 2, long before a generous timeout and with a small peak
memory (before: hpa-sim and hpa-udp-rig reached a 4 GB cap in 62 s). The parser itself
(:func:`hpa_core.ros_yaml.parse_yaml`, :func:`hpa_bag.yaml_safe.safe_load`) is checked
directly too: aliases, merge keys and deep nesting are refused, ROS numbers still resolve.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hpa_bag.yaml_safe import YamlRefused as BagYamlRefused
from hpa_bag.yaml_safe import safe_load
from hpa_core.ros_yaml import MAX_DEPTH, YamlRefused, parse_yaml

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
GOLDEN = ROOT / "tests/golden/guide_circle_250ms"
#: generous: the tools' imports take seconds on a loaded machine; the parse takes < 1 ms
TIMEOUT = 120.0
#: peak RSS a tool may reach on a bomb [kB] (the tools need ~150-300 MB to start)
MAX_RSS_KB = 1_500_000


def bomb(levels: int = 9, indent: str = "    ") -> list[str]:
    lines = [f'{indent}a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    names = "abcdefghijklmnop"
    for prev, name in zip(names, names[1:levels], strict=False):
        lines.append(f"{indent}{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return lines


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("bombs")
    params = d / "bomb.yaml"
    params.write_text("\n".join(["/**:", "  ros__parameters:", *bomb()]) + "\n")
    spec = d / "sweep.yaml"
    spec.write_text("\n".join(["name: bomb", "values:", *bomb(indent="  ")]) + "\n")
    bag = d / "bag"
    shutil.copytree(GOLDEN, bag)
    (bag / "metadata.yaml").write_text(
        "\n".join(["rosbag2_bagfile_information:", *bomb(indent="  ")]) + "\n")
    return {"params": params, "spec": spec, "bag": bag}


def _exe(name: str) -> str:
    path = BIN / name
    if not path.exists():
        pytest.skip(f"{name} not installed in this environment")
    return str(path)


def run_tool(cmd: list[str]) -> tuple[int, list[str], float, int]:
    """(exit status, non-empty output lines, wall time [s], peak RSS [kB]) of one run."""
    import tempfile
    import threading

    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with tempfile.TemporaryFile("w+") as out:
        t0 = time.monotonic()
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, text=True, env=env,
                                cwd=ROOT)
        timer = threading.Timer(TIMEOUT, proc.kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)  # this child's own peak RSS
        finally:
            timer.cancel()
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.monotonic() - t0
        out.seek(0)
        lines = [ln for ln in out.read().splitlines() if ln.strip()]
    if wall >= TIMEOUT:
        pytest.fail(f"{cmd[0]} still running after {TIMEOUT} s")
    return proc.returncode, lines, wall, usage.ru_maxrss


CASES = {
    "hpa-sim scenario": lambda f: [_exe("hpa-sim"), str(f["params"])],
    "hpa-sim --params-file": lambda f: [_exe("hpa-sim"), "hold", "--params-file", str(f["params"])],
    "hpa-sweep": lambda f: [_exe("hpa-sweep"), str(f["spec"])],
    "hpa-udp-rig": lambda f: [_exe("hpa-udp-rig"), "--mode", "lockstep", "--params-file",
                              str(f["params"])],
    "hpa-udp-host": lambda f: [_exe("hpa-udp-host"), "--params-file", str(f["params"])],
    "hpa-driver-check": lambda f: [_exe("hpa-driver-check"), "--params-file", str(f["params"])],
    "hpa-report --params-file": lambda f: [_exe("hpa-report"), str(GOLDEN), "--params-file",
                                           str(f["params"])],
    "hpa-replay-check": lambda f: [_exe("hpa-replay-check"), str(GOLDEN), "--params-file",
                                   str(f["params"])],
    "hpa-suite": lambda f: [_exe("hpa-suite"), str(f["params"])],
    "hpa-report metadata.yaml": lambda f: [_exe("hpa-report"), str(f["bag"])],
    "hpa-play metadata.yaml": lambda f: [_exe("hpa-play"), str(f["bag"])],
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_alias_bomb_is_one_line_and_exit_2(files, case):
    rc, lines, wall, rss = run_tool(CASES[case](files))
    print(f"{case}: exit {rc}, {wall:.2f} s, peak RSS {rss / 1024:.0f} MB: {lines}")
    assert rc == 2, lines
    assert len(lines) == 1, lines
    assert "alias" in lines[0]
    assert "Traceback" not in lines[0]
    assert rss < MAX_RSS_KB, rss


def test_hpa_recover_rebuilds_a_bomb_metadata_yaml(files, tmp_path):
    """hpa-recover never reads the bad metadata.yaml into memory: it rebuilds it."""
    rc, lines, _, rss = run_tool([_exe("hpa-recover"), str(files["bag"]), "-o",
                                  str(tmp_path / "ok")])
    assert rc == 0, lines
    assert rss < MAX_RSS_KB
    assert yaml.safe_load((tmp_path / "ok" / "metadata.yaml").read_text())


@pytest.mark.parametrize("cmd", [
    ["hpa-sim", "hold", "--duration", "-1"],
    ["hpa-sim", "hold", "--duration", "nan"],
    ["hpa-sim", "hold", "--duration", "1e-6"],  # shorter than one control period
    ["hpa-record", "-o", "{tmp}/r", "--flush-interval", "-1"],
    ["hpa-record", "-o", "{tmp}/r", "--max-bag-duration", "-1"],
    ["hpa-record", "-o", "{tmp}/r", "--discovery-interval", "0"],
    ["hpa-play", str(GOLDEN), "--delay", "-1"],
    ["hpa-play", str(GOLDEN), "--start-offset", "-1"],
    ["hpa-replay-check", str(GOLDEN), "--rate", "-1"],
    ["hpa-replay-check", str(GOLDEN), "--timeout", "-1"],
    ["hpa-udp-host", "--open-timeout", "-1"],
    ["hpa-udp-rig", "--mode", "lockstep", "--command-timeout", "-1"],
    ["hpa-report", str(GOLDEN), "-o", "{tmp}/r", "--settle", "-1"],
    ["hpa-report", str(GOLDEN), "-o", "{tmp}/r", "--settle", "nan"],
    ["hpa-bench", "--duration", "-1"],
    ["hpa-bench", "--suite", "--repeat", "0"],
], ids=lambda c: " ".join(c[:1] + c[-2:]))
def test_bad_durations_are_one_line_and_exit_2(cmd, tmp_path):
    rc, lines, _, _ = run_tool([_exe(cmd[0]), *(a.format(tmp=tmp_path) for a in cmd[1:])])
    assert rc == 2, lines
    assert len(lines) == 1, lines
    assert cmd[-2] in lines[0], lines


# -------------------------------------------------------------------- the parsers ----
@pytest.mark.parametrize("load,refused", [(parse_yaml, YamlRefused), (safe_load, BagYamlRefused)],
                         ids=["ros_yaml", "bag"])
def test_parsers_refuse_aliases_and_depth(load, refused):
    t0 = time.process_time()
    with pytest.raises(refused, match="alias"):
        load("\n".join(bomb(indent="")))
    assert time.process_time() - t0 < 5.0  # refused at the first alias, not expanded
    with pytest.raises(refused, match="alias"):
        load("base: &b {x: 1}\nother:\n  <<: *b\n")  # merge keys need aliases too
    with pytest.raises(refused, match="deeper"):
        load("x: " + "[" * (MAX_DEPTH + 5) + "]" * (MAX_DEPTH + 5))
    assert load("x: " + "[" * 10 + "1" + "]" * 10) == {"x": [[[[[[[[[[1]]]]]]]]]]}
    assert load("a: &anchor 1\nb: 2\n") == {"a": 1, "b": 2}  # an anchor alone is harmless
    with pytest.raises(yaml.YAMLError):
        load("a: [1, 2\n")
    assert isinstance(refused("x"), yaml.YAMLError)


def test_ros_numbers_still_resolve():
    assert parse_yaml("a: 1e-4\nb: 3.0e5\nc: 7\nd: .inf\n") == {"a": 1e-4, "b": 3.0e5, "c": 7,
                                                              "d": float("inf")}


def test_huge_text_is_refused_without_parsing():
    from hpa_core.ros_yaml import MAX_BYTES

    with pytest.raises(YamlRefused, match="more than"):
        parse_yaml("#" * (MAX_BYTES + 1))
