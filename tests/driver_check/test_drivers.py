"""hpa-driver-check against the driver template: it passes, and each broken driver fails its check.

Real processes on the test's own DDS domain, as a user runs them: ``hpa-driver`` in real time
(the ``hold`` scenario made long) with ``driver.adapter:=sim``, and with ``driver.adapter:=udp``
beside a real-time ``hpa-udp-rig``; then ``tests/driver_check/broken_driver.py VARIANT``, the
template with exactly one fault (a lab adapter or a subclass of the node). The checker runs
every check each time; the test reads its JSON: the good drivers PASS everything, a broken
one FAILs exactly the ids of its fault and PASSes the rest, except the checks that cannot run
without what the fault breaks, which SKIP with the reason (asserted by id). The figures are
printed (``-s``), not asserted beyond the checker's own limits. A timing check that fails
where the fault does not explain it is run once more on its own (:func:`check_retrying`):
this machine is shared and has 2 cores, and one stall must not fail a run; a fault fails
twice.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ROOT, exe, ros_args

pytestmark = pytest.mark.integration

HERE = Path(__file__).resolve().parent
DRIVER_ARGS = ("timing.mode:=realtime", "loop.duration:=600.0")
#: the printed figures of a passing run
FIGURES = ("rate", "jitter", "continuity", "clock", "direction", "watchdog", "single_source",
           "inactive_hold")


def check(ros_env, tmp_path, *extra, timeout=150, name="check"):
    """Run hpa-driver-check (every check); (completed process, its JSON document)."""
    out = tmp_path / f"{name}.json"
    r = subprocess.run([exe("hpa-driver-check"), "--json", str(out), *extra], env=ros_env,
                       capture_output=True, text=True, timeout=timeout)
    assert "Traceback" not in r.stderr, r.stderr
    assert out.exists(), r.stdout + r.stderr
    return r, json.loads(out.read_text())


#: checks whose figures a stall of this shared 2-core machine can push over the limit in one
#: run (a simulated rig in real time slows down with a starved driver; a checker stall
#: empties a position window): a FAIL of one of these that the driver's fault does not
#: explain is run once more, alone
TIMING = {"rate", "jitter", "continuity", "clock", "direction", "watchdog", "single_source"}


def check_retrying(ros_env, tmp_path, capsys, expected_fails, *extra):
    """:func:`check`; an unexpected FAIL of TIMING ids alone is re-run once with ``--only``.

    Returns (first run's process, its document, the results with the re-run ones replaced).
    An expected FAIL is never re-run, and anything else failing twice stays a FAIL.
    """
    r, doc = check(ros_env, tmp_path, *extra)
    results = dict(doc["results"])
    again = {k for k, v in results.items() if v == "FAIL"} - set(expected_fails)
    if again and again <= TIMING:
        r2, doc2 = check(ros_env, tmp_path, *extra, "--only", ",".join(sorted(again)),
                         name="retry")
        results.update(doc2["results"])
        with capsys.disabled():
            print(f"\n[driver-check] re-ran {', '.join(sorted(again))}: "
                  + "; ".join(f"{c['id']} {c['status']} {c['measured']}" for c in doc2["checks"]))
    return r, doc, results


#: the UDP runs' control rate [Hz]: the shipped 1 kHz. The driver publishes each of the rig's
#: samples on its arrival (driver.arrival_polls): 10 of 10 checker runs passed at 1 kHz, 97.9-
#: 99.5 % delivered; the timer-paced loop before (arrival_polls 1) passed 4 of 5 and 9 of 12
#: (docs/driver.md, "Checking a driver", "UDP at 1 kHz"), so CI ran this at 500 Hz then
UDP_RATE = 1000.0


def start_udp_rig(procs, rate: float) -> int:
    """hpa-udp-rig in real time on a free port (the rig picks it); the port."""
    rig = procs.start("udp_rig", [exe("hpa-udp-rig"), "--scenario", "hold", "-p",
                                  "loop.duration:=600.0", "-p",
                                  f"loop.rate:={rate:g}", "--mode", "realtime",
                                  "--host", "127.0.0.1", "--port", "0"])
    line = rig.wait_line("hpa-udp-rig: listening on")
    return int(re.search(r"127\.0\.0\.1:(\d+) ", line).group(1))


def setup(procs, adapter: str, rate: float | None = None
          ) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(driver parameters, checker arguments) of ``adapter`` (sim; udp: a rig is started).

    ``rate``: ``loop.rate`` of every process (default: the files', and
    UDP_RATE for udp).
    """
    if adapter == "udp":
        rate = rate or UDP_RATE
        port = start_udp_rig(procs, rate)
        args = ("driver.adapter:=udp", "driver.udp.host:=127.0.0.1", f"driver.udp.port:={port}")
    else:
        args = (f"driver.adapter:={adapter}",)
    if rate is None:
        return args, ()
    p = f"loop.rate:={rate:g}"
    return (*args, p), ("-p", p)


def _figures(doc, ids, detail=False) -> str:
    checks = {c["id"]: c for c in doc["checks"]}
    return "; ".join(f"{k}: {checks[k]['measured']}"
                     + (f" ({checks[k]['detail']})" if detail and checks[k]["detail"] else "")
                     for k in ids)


@pytest.mark.parametrize("adapter", ["sim", "udp"])
def test_the_template_driver_passes_every_check(procs, ros_env, tmp_path, capsys, adapter):
    # started unconfigured, as the suite starts it: the checker brings it up itself
    args, check_args = setup(procs, adapter)
    drv = procs.start("driver", [exe("hpa-driver"), *ros_args("hold", *DRIVER_ARGS, *args,
                                                                 "autostart:=false")])
    drv.wait_line("hpa-driver: unconfigured")
    r, doc, results = check_retrying(ros_env, tmp_path, capsys, (), *check_args)
    from hpa_driver_check.checks import CHECKS
    assert results == dict.fromkeys(CHECKS, "PASS"), r.stdout
    assert r.returncode == (1 if "FAIL" in doc["results"].values() else 0), r.stderr
    checks = {c["id"]: c for c in doc["checks"]}
    names = [t[0] for t in checks["lifecycle"]["values"]["transitions"]]
    assert names == ["configure", "activate", "deactivate", "activate", "deactivate", "cleanup",
                     "configure", "activate"]
    assert doc["config"]["command_timeout_from"] == "the driver's plant.command_timeout"
    assert drv.alive()  # left running (and active)
    with capsys.disabled():
        print(f"\n[driver-check] hpa-driver {adapter} in {doc['duration_s']:.1f} s: "
              + _figures(doc, FIGURES))


#: (variant of broken_driver.py, the ids it must FAIL, the ids that SKIP: they need what
#: the fault breaks); every other id must PASS
BROKEN = [
    ("helper_node", {"types"}, set()),
    # no joint_states sample is valid: the checks on positions and speeds cannot run
    ("joint_names", {"names"}, {"gravity", "zero_hold", "direction", "watchdog",
                                "single_source", "inactive_hold"}),
    ("nan_velocity", {"finite"}, set()),
    ("base_link", {"frame"}, set()),
    ("half_rate", {"rate"}, set()),
    ("stalls", {"jitter"}, set()),
    ("hangs", {"continuity"}, set()),
    ("republishes", {"monotonic"}, set()),
    ("wrench_stamp", {"same_stamp"}, set()),
    ("clock_behind", {"clock"}, set()),
    ("rod_sign", {"pressure_range"}, set()),
    ("bar", {"gravity"}, set()),
    ("valve_offset", {"zero_hold"}, set()),
    ("pitch_sign", {"direction"}, set()),
    ("no_watchdog", {"watchdog"}, set()),
    ("any_source", {"single_source"}, set()),
    ("no_reopen", {"lifecycle"}, set()),
    ("moves_inactive", {"inactive_hold"}, set()),
]
#: variant -> loop.rate [Hz] (default: the shipped 1 kHz). ``stalls`` at
#: 500 Hz: a stall long enough to show in the jitter (8 ms) then costs 4 periods, not 8, so
#: the samples delivered stay far above the rate check's 50 % on this loaded machine
RATES = {"stalls": 500.0}


@pytest.mark.parametrize(("variant", "fails", "skips"), BROKEN, ids=[v for v, _, _ in BROKEN])
def test_a_broken_driver_fails_exactly_its_check(procs, ros_env, tmp_path, capsys, variant,
                                                fails, skips):
    from hpa_driver_check.checks import CHECKS

    procs.env["PYTHONPATH"] = str(ROOT)  # the lab adapters: tests.driver_check.broken_driver
    args, check_args = setup(procs, "sim", RATES.get(variant))
    drv = procs.start("driver", [sys.executable, str(HERE / "broken_driver.py"), variant,
                                 *ros_args("hold", *DRIVER_ARGS, *args)])
    drv.wait_line("hpa-driver: ready")
    r, doc, res = check_retrying(ros_env, tmp_path, capsys, fails, *check_args)
    with capsys.disabled():
        print(f"\n[driver-check] broken {variant}: " + _figures(doc, sorted(fails), True))
    assert r.returncode == 1, r.stdout + r.stderr
    assert {k for k, v in res.items() if v == "FAIL"} == fails, r.stdout
    assert {k for k, v in res.items() if v == "SKIP"} == skips, r.stdout
    assert set(res) == set(CHECKS)
    assert all(c["detail"] for c in doc["checks"] if c["status"] == "SKIP"), r.stdout
