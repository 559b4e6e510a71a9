"""Bad sweep files stop before anything runs, with one line naming the culprit; a point that
fails while running becomes a row with its reason."""

from __future__ import annotations

import pytest
from hpa_sweep.store import read_table

from .conftest import run_tool, write_sweep

BAD = {
    "unknown axis": ("axes: {controller.rhoo: {values: [3.0]}}",
                     "'controller.rhoo' is not a parameter (did you mean controller.rho?)"),
    "value out of range": ("axes: {controller.rho: {values: [3.0, -1.0]}}",
                           "axis controller.rho value -1.0: controller.rho: -1.0 - is outside"),
    "wrong type": ("axes: {scenario.sim.sensor_delay: {values: [1.5]}}",
                   "scenario.sim.sensor_delay: expected an integer"),
    "range bound": ("axes: {valve.zeta: {range: [0.5, 9.0]}}\nsampling: {samples: 3}",
                    "axis valve.zeta bound 9: valve.zeta"),
    "cross-field": ("axes: {cylinder.A_1: {scale: [1.0, 0.5]}}",
                    "point cylinder.A_1:scale = 0.5: cylinder.A_2: rod-side area must be smaller"),
    "bad case": ("axes: {c: {cases: {a: {arm.I_00: 1.0}}}}", "case a: 'arm.I_00' is not a parameter"),
    "range without sampling": ("axes: {controller.rho: {range: [1.0, 2.0]}}", "give sampling"),
    "unknown controller": ("controllers: [pasive]", "controllers must be a list from"),
    "vector element": ('axes: {"controller.rho[1]": {values: [1.0]}}', "controller.rho is not a vector"),
    "unknown set": ("set: {controler.rho: 3.0}",
                    "set: 'controler.rho' is not a parameter (did you mean controller.rho?)"),
    "wrong type in set": ("set: {controller.rho: seven}",
                          "controller.rho: expected a number, got 'seven'"),
    "wrong type in axis": ("axes: {controller.rho: {values: [3.0, seven]}}",
                           "axis controller.rho value 'seven': controller.rho: expected a number"),
    "node setting as axis": ("axes: {timing.mode: {values: [lockstep]}}",
                             "'timing.mode' is not a parameter"),
}


def test_bad_params_file_of_a_sweep_names_the_file(tmp_path):
    (tmp_path / "extra.yaml").write_text("/**:\n  ros__parameters:\n    controler: {rho: 3.0}\n")
    f = write_sweep(tmp_path / "bad.yaml", "scenario: amplify_sine\nduration: 0.2\n"
                                           "params_files: [extra.yaml]\n")
    r = run_tool("hpa-sweep", str(f), "-o", str(tmp_path / "out"), cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == ("hpa-sweep: bad.yaml: controler.rho: unknown parameter (did you "
                                f"mean controller.rho?) (from {tmp_path / 'extra.yaml'})"), r.stderr


@pytest.mark.parametrize("case", list(BAD))
def test_bad_sweep_is_one_line_and_runs_nothing(tmp_path, case):
    body, message = BAD[case]
    f = write_sweep(tmp_path / "bad.yaml", f"scenario: amplify_sine\nduration: 0.2\n{body}\n")
    r = run_tool("hpa-sweep", str(f), "-o", str(tmp_path / "out"), cwd=tmp_path)
    assert r.returncode == 2
    err = r.stderr.strip()
    assert err.startswith("hpa-sweep: bad.yaml") and "\n" not in err, err
    assert message in err, err
    assert "Traceback" not in r.stderr and not (tmp_path / "out").exists()


def test_missing_sweep_file(tmp_path):
    r = run_tool("hpa-sweep", str(tmp_path / "nope.yaml"))
    assert r.returncode == 2 and r.stderr.strip() == f"hpa-sweep: no sweep file {tmp_path / 'nope.yaml'}"


def test_failed_point_is_a_row(tmp_path):
    # at 50 Hz with one RK4 step per period the hydraulics blow up: the geometry of the
    # runaway state raises inside the plant. The sweep carries on and reports it.
    f = write_sweep(tmp_path / "fail.yaml", """\
        scenario: amplify_sine
        duration: 0.2
        controllers: [passive, baseline]
        set: {scenario.sim.substeps: 1}
        axes:
          loop.rate: {values: [1000.0, 50.0]}
    """)
    r = run_tool("hpa-sweep", str(f), "-o", str(tmp_path / "out"), "--jobs", "2")
    assert r.returncode == 0, r.stderr
    assert "4/4 points" in r.stdout and "2 not ok" in r.stdout
    cols, _ = read_table(tmp_path / "out" / "table.parquet")
    for rate, status, reason, stable in zip(cols["loop.rate"], cols["status"],
                                            cols["reason"], cols["stable"], strict=True):
        if rate == 1000.0:
            assert status == "ok" and reason == "" and stable is True
        else:
            assert status in ("failed", "diverged") and reason, reason
            assert stable in (None, False)
