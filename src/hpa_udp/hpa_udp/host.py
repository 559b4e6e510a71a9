"""``hpa-udp-host``: a tiny host for ``hpa-udp-rig``; the control loop through the UDP adapter.

:func:`run_host` runs a scenario's :class:`hpa_core.control_loop.ControlLoop` (controller
and guidance made by :mod:`hpa_core.setup_run`, as :func:`hpa_core.simulator.simulate` gets
them) on a :class:`~hpa_udp.adapter.UdpAdapter` with :class:`hpa_core.port_loop.PortLoop`
(read, step, write), one tick per new sample, until the rig reports the scenario done. It
records the same series as :func:`simulate` (true state and forces from the rig's ground
truth, measurements, commands, controller and guidance state), so :func:`bit_differences`
can compare the two bit for bit: in lock-step they are equal.

The command line connects to a running rig (``--host``/``--port``) or, with
``--start-rig``, starts ``hpa-udp-rig`` itself on a free port with the same parameters and
stops it (SIGTERM) at the end; ``--compare`` also runs :func:`simulate` and exits 1 unless
the UDP run equals it bit for bit.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hpa_core.control_loop import ControlLoop
from hpa_core.hardware import DeviceLimits
from hpa_core.loader import RunConfig, load, parse_override
from hpa_core.params import ConfigError
from hpa_core.plant import STATE_NAMES
from hpa_core.port_loop import PortLoop
from hpa_core.setup_run import default_files, make_controller, make_guidance
from hpa_core.simulator import TRUTH_KEYS, simulate

from .adapter import UdpAdapter
from .protocol import DEFAULT_PORT, RigUnavailable
from .rig import MODES

__all__ = ["HostRun", "run_host", "bit_differences", "MEAS_KEYS", "main"]

PROG = "hpa-udp-host"
#: simulate()'s names of the measured channels, in Measurement order
MEAS_KEYS = ("meas_theta", "meas_x", "meas_theta_dot", "meas_x_dot", "meas_P_theta",
             "meas_P_rod", "meas_P_m1", "meas_P_m2", "meas_F_X", "meas_F_Y")


@dataclass
class HostRun:
    """What a host run recorded.

    Attributes
    ----------
    k : list of int
        Sample index of each tick.
    data : dict of str to list of float
        The series of :class:`hpa_core.simulator.SimResult` (same keys), one value per tick.
    final_truth : tuple of floats or None
        Ground truth of the done sample (the state after the last period).
    counters : dict of str to int
        The adapter's transport counters at the end.
    watchdog : int
        Samples read that carried the rig's watchdog flag (real time: zero flow applied).

    """

    k: list[int] = field(default_factory=list)
    data: dict[str, list[float]] = field(default_factory=dict)
    final_truth: tuple[float, ...] | None = None
    counters: dict[str, int] = field(default_factory=dict)
    watchdog: int = 0


def run_host(adapter: UdpAdapter, loop: ControlLoop, dt: float, *, sample_timeout: float = 5.0,
             max_samples: int | None = None) -> HostRun:
    """Enable the rig and tick ``loop`` on every new sample until the rig is done.

    Parameters
    ----------
    adapter : UdpAdapter
        An open adapter.
    loop : ControlLoop
        Guidance then controller.
    dt : float
        Control period [s] (for the loop's tick statistics).
    sample_timeout : float
        Give up when no new sample came for this long [s].
    max_samples : int, optional
        Stop after this many ticks.

    Raises
    ------
    RigUnavailable
        No new sample within ``sample_timeout`` (or the rig said bye) before the end.

    """
    out = HostRun()
    rows = out.data
    port_loop = PortLoop(adapter, loop, dt)
    adapter.enable()
    while max_samples is None or len(out.k) < max_samples:
        if not adapter.wait(sample_timeout):
            raise RigUnavailable(
                f"the UDP rig at {adapter.host}:{adapter.port} sent no new sample for "
                f"{sample_timeout:g} s" + (" (it stopped)" if adapter.rig_closed else ""))
        if adapter.done:
            adapter.read()
            tr = adapter.truth_row()
            out.final_truth = None if tr is None else tr[1]
            break
        step = port_loop.tick()
        m = port_loop.last[0]
        out.k.append(adapter.sample.seq)
        out.watchdog += adapter.sample.watchdog
        tr = adapter.truth_row()
        truth = dict(zip(*tr, strict=True)) if tr is not None else {}
        vals: list[tuple[str, float]] = [(n, truth[n]) for n in (*STATE_NAMES, *TRUTH_KEYS)
                                         if n in truth]
        vals += zip(MEAS_KEYS, (*m.q, *m.qd, *m.pressures, *m.F_handle), strict=True)
        vals += [("Q_theta_cmd", step.Q[0]), ("Q_x_cmd", step.Q[1]),
                 ("F_guide_0", step.F_guide[0]), ("F_guide_1", step.F_guide[1])]
        if step.control is not None:
            vals += [("ctrl_" + key, v) for key, v in step.control.flat().items()]
        if step.guidance is not None:
            vals += [("guide_" + key, v) for key, v in step.guidance.flat().items()]
        for key, v in vals:
            rows.setdefault(key, []).append(v)
    out.counters = adapter.counters
    return out


def _bits(v: float) -> bytes:
    return struct.pack("<d", v)


def bit_differences(a: Mapping[str, Sequence[float]], b: Mapping[str, Any]
                    ) -> dict[str, int]:
    """Per series, the number of samples whose float64 bits differ; ``{}``: equal.

    A series missing from one side, or a length mismatch, counts every sample of the longer.
    """
    out: dict[str, int] = {}
    for key in sorted(set(a) | set(b)):
        if key not in a or key not in b:
            out[key] = len(a.get(key, ())) or len(b[key])
            continue
        xs = list(a[key])
        ys = b[key].tolist() if hasattr(b[key], "tolist") else list(b[key])
        n = sum(_bits(x) != _bits(y) for x, y in zip(xs, ys, strict=False))
        n += abs(len(xs) - len(ys))
        if n:
            out[key] = n
    return out


# ---------------------------------------------------------------------- command line ----
class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2
        self.exit(2, f"{self.prog}: {message} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("--params-file", action="append", default=[], metavar="FILE",
                    help="ROS 2 parameter file (repeatable), as for hpa-udp-rig")
    ap.add_argument("-p", dest="overrides", action="append", default=[],
                    metavar="NAME:=VALUE", help="parameter override (repeatable)")
    ap.add_argument("--scenario", metavar="NAME|PATH",
                    help="scenario (default amplify_sine when no --params-file is given)")
    ap.add_argument("--host", default="127.0.0.1", help="rig address (default %(default)s)")
    ap.add_argument("--port", type=int, default=DEFAULT_PORT,
                    help="rig UDP port (default %(default)s)")
    ap.add_argument("--open-timeout", type=float, default=5.0, metavar="S",
                    help="wait this long for the rig's first sample [s] (default %(default)s)")
    ap.add_argument("--start-rig", choices=MODES, metavar="MODE",
                    help="start hpa-udp-rig in this mode (lockstep|realtime) on a free port "
                         "with the same parameters, stop it at the end")
    ap.add_argument("--compare", action="store_true",
                    help="also run simulate() and exit 1 unless the UDP run equals it bit "
                         "for bit (lock-step)")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    return ap


def _config_args(a: argparse.Namespace) -> list[str]:
    out = [f"--params-file={f}" for f in a.params_file]
    out += [f"-p{o}" for o in a.overrides]
    if a.scenario is not None:
        out.append(f"--scenario={a.scenario}")
    return out


def _start_rig(a: argparse.Namespace) -> tuple[subprocess.Popen, int]:
    cmd = [sys.executable, "-m", "hpa_udp.rig", *_config_args(a), "--mode", a.start_rig,
           "--host", a.host, "--port", "0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    line = proc.stdout.readline()
    if " listening on " not in line:
        proc.wait(timeout=30)
        err = proc.stderr.read().strip().splitlines()
        raise RigUnavailable(err[-1] if err else "hpa-udp-rig did not start")
    return proc, int(line.split(" listening on ", 1)[1].split(" ", 1)[0].rsplit(":", 1)[1])


def _stop_rig(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:  # pragma: no cover
        proc.kill()
        proc.wait()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``hpa-udp-host``."""
    a = _parser().parse_args(argv)
    if not (math.isfinite(a.open_timeout) and 0 < a.open_timeout <= 3600):  # as hpa-udp-rig
        print(f"{PROG}: --open-timeout {a.open_timeout:g}: expected a time in (0, 3600] s",
              file=sys.stderr)
        return 2
    try:
        files = ([] if a.scenario is None and a.params_file
                 else [str(f) for f in default_files(a.scenario or "amplify_sine")])
        run: RunConfig = load([*files, *a.params_file], [parse_override(o) for o in a.overrides])
        controller, guidance = make_controller(run), make_guidance(run)
    except (ConfigError, FileNotFoundError, ValueError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    dt = 1.0 / run.loop.rate
    proc = None
    port = a.port
    t0 = time.perf_counter()
    try:
        if a.start_rig:
            proc, port = _start_rig(a)
        adapter = UdpAdapter(a.host, port, DeviceLimits.from_rig(run.rig),
                             open_timeout=a.open_timeout)
        adapter.open()
        try:
            rec = run_host(adapter, ControlLoop(controller, guidance), dt)
        finally:
            adapter.close()
    except RigUnavailable as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 1
    finally:
        if proc is not None:
            _stop_rig(proc)
    wall = time.perf_counter() - t0
    c = rec.counters
    out: dict[str, Any] = {"scenario": run.scenario.name, "rig": f"{a.host}:{port}",
                           "samples": len(rec.k), "wall_time_s": round(wall, 3),
                           "watchdog_samples": rec.watchdog,
                           **{k: c[k] for k in ("lost", "late", "duplicate", "resent",
                                                "corrupt", "overwritten", "command_resends",
                                                "rig_resent")
                              if k in c}}
    code = 0
    if a.compare:
        sim = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
        diff = bit_differences(rec.data, sim.data)
        final = list(rec.final_truth[:len(STATE_NAMES)]) if rec.final_truth else []
        if [_bits(v) for v in final] != [_bits(v) for v in sim.meta["final_state"]]:
            diff["final_state"] = 1
        out["series_compared"] = len(sim.data)
        out["equal_to_simulate"] = not diff
        if diff:
            out["differing_series"] = diff
            code = 1
    if a.json:
        print(json.dumps(out, sort_keys=True))
    else:
        print(f"{PROG}: scenario {out['scenario']} through the UDP rig at {out['rig']}")
        for k, v in out.items():
            if k not in ("scenario", "rig"):
                print(f"  {k:24s} {v}")
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
