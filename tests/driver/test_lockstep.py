"""Lock-step runs of the driver template against the offline reference ``simulate()``.

The driver writes ``plant.trajectory_csv`` from its adapter's ground truth (the plant's
columns and values, :mod:`hpa_driver.trajectory`); the comparison is exact (==), as
``tests/nodes/test_lockstep.py`` does for the plant:

* the suite (``hpa-suite --driver sim``: controller + driver) on amplify_sine;
* the driver alone with the controller and guidance in its process (``plant.in_process``) on
  guide_circle;
* the suite over UDP (``--driver udp``: driver + ``hpa-udp-rig``), once package ``hpa_udp``
  is installed.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys

import pytest

from ..nodes.test_lockstep import assert_identical, read_csv, reference
from .conftest import BIN_DIR, exe, ros_args

pytestmark = pytest.mark.integration

HAVE_UDP = (importlib.util.find_spec("hpa_udp") is not None
            and shutil.which("hpa-udp-rig", path=str(BIN_DIR)) is not None)


def run_suite(procs, scenario, *args, extra=()):
    """``hpa-suite SCENARIO ARGS -- EXTRA``; returns its process (exited)."""
    cmd = [sys.executable, "-m", "hpa_procs.suite", scenario, "--domain", procs.env["ROS_DOMAIN_ID"],
           "--logs", str(procs.log_dir / "suite"), *args, "--", *extra]
    p = procs.start("suite", cmd)
    assert p.wait(timeout=240) == 0, "\n".join(p.lines) + p.stderr()
    return p


@pytest.mark.parametrize("driver", ["sim", pytest.param("udp", marks=pytest.mark.skipif(
    not HAVE_UDP, reason="hpa_udp (hpa-udp-rig, UdpAdapter) is not installed yet"))])
def test_suite_with_the_driver_reproduces_simulate(procs, tmp_path, driver):
    out = tmp_path / "traj.csv"
    p = run_suite(procs, "amplify_sine", "--driver", driver,
                  extra=("-p", "loop.duration:=0.5", "-p", f"plant.trajectory_csv:={out}"))
    text = "\n".join(p.lines)
    assert "hpa-driver: ready" in text and "done (driver exit code 0)" in text, text
    assert "hpa-plant" not in text
    assert_identical(read_csv(out), reference("amplify_sine", 0.5))
    err = (procs.log_dir / "suite" / "driver.err").read_text()
    assert "end of scenario after 500 samples" in err and "Traceback" not in err


def test_in_process_lockstep_driver_reproduces_simulate(procs, tmp_path):
    out = tmp_path / "inproc.csv"
    drv = procs.start("driver", [exe("hpa-driver"), *ros_args(
        "guide_circle", "timing.mode:=lockstep", "plant.in_process:=true",
        "plant.wait_subscribers:=0", "loop.duration:=0.3",
        f"plant.trajectory_csv:={out}")])
    assert drv.wait(timeout=240) == 0, drv.stderr()
    assert "Traceback" not in drv.stderr()
    assert_identical(read_csv(out), reference("guide_circle", 0.3))
