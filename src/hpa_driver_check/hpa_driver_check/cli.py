"""``hpa-driver-check``: check that whatever provides the plant topics meets the driver contract.

::

    hpa-driver-check [--node /hpa/plant] [--scenario hold] [--params-file FILE]... [-p N:=V]...
                     [--command-timeout S] [--timeout S] [--only ID,ID] [--json FILE] [--list]
                     [tolerance options]

Point it at a running driver (or ``hpa-plant`` in real time): it joins as ``/hpa/controller``
(the command source a driver accepts), so no controller may run at the same time. It reads
the rig's parameter files through the core's loader (default: the shipped configuration of
the scenario) for the rate, limits and physics it expects, runs the checks
(:data:`hpa_driver_check.checks.CHECKS`, ``--list``) and prints a table of PASS / FAIL / SKIP
with the measured figure and the limit. It commands only small flows (the test speeds, well
inside the device limits) for a fraction of a second each, and leaves the driver active.

Exit status: 0 nothing FAILed; 1 a check FAILed; 2 a usage or configuration error, or no
driver found within ``--timeout`` (one line on stderr); 130 interrupted.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

from .checks import CHECKS
from .report import document, exit_code, table
from .tolerances import add_options, from_options

__all__ = ["main", "build_parser"]

PROG = "hpa-driver-check"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (exit 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{PROG}: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``hpa-driver-check`` argument parser."""
    p = _Parser(prog=PROG, description=(
        "Check a driver (or hpa-plant in real time) against the suite's driver contract "
        "(docs/driver.md, 'Checking a driver'): message types, names, rate and jitter, stamps and "
        "clock, "
        "units, zero flow, flow direction, watchdog, single command source and lifecycle. "
        "Joins as /hpa/controller: stop the controller first. Exit 0: nothing failed; 1: a "
        "check failed; 2: usage or configuration error, or no driver found."))
    p.add_argument("--node", default="/hpa/plant",
                   help="fully qualified name of the driver node; its namespace holds the topics "
                        "(default /hpa/plant)")
    p.add_argument("--scenario", default="hold",
                   help="scenario whose default parameter files (rig, controller, guidance, "
                        "scenario) describe the rig (default hold)")
    p.add_argument("--params-file", action="append", default=[], metavar="FILE",
                   help="more ROS parameter files merged on top, e.g. your my_rig.yaml "
                        "(repeatable)")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                   help="override one parameter (repeatable)")
    p.add_argument("--command-timeout", type=float, default=None, metavar="S",
                   help="the driver's watchdog timeout when it has no parameter service "
                        "(default: plant.command_timeout of the parameter files)")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                   help="how long to wait for the driver and its first samples (default 10)")
    p.add_argument("--only", metavar="ID,ID", help="run only these checks (see --list)")
    p.add_argument("--json", metavar="FILE",
                   help="also write the results as JSON (results[id] is PASS, FAIL or SKIP)")
    p.add_argument("--list", action="store_true", help="list the checks and exit")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    add_options(p)
    return p


def _ids(only: str | None) -> list[str]:
    if not only:
        return list(CHECKS)
    ids = [s.strip() for s in only.split(",") if s.strip()]
    unknown = [i for i in ids if i not in CHECKS]
    if unknown:
        raise ValueError(f"unknown check {', '.join(unknown)} (known: {', '.join(CHECKS)})")
    return ids


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``hpa-driver-check`` (exit status in the module docstring)."""
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.list:
        width = max(map(len, CHECKS))
        for cid, what in CHECKS.items():
            print(f"{cid.ljust(width)}  {what}")
        return 0

    def fail(message: str) -> int:
        sys.stderr.write(f"{PROG}: {message}\n")
        return 2

    from hpa_core.params import ConfigError

    from .expect import load_expectation

    try:
        ids = _ids(args.only)
        tol = from_options(args)
        if not args.node.startswith("/"):
            raise ValueError(f"--node {args.node!r}: give the fully qualified name (/hpa/plant)")
        if args.timeout <= 0 or (args.command_timeout is not None and args.command_timeout <= 0):
            raise ValueError("--timeout and --command-timeout must be > 0")
        exp = load_expectation(args.scenario, args.params_file, args.param, node=args.node)
    except (ValueError, FileNotFoundError) as exc:
        return fail(str(exc))
    except ConfigError as exc:
        return fail(f"invalid parameter {exc}")
    if args.json:
        try:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return fail(f"--json {args.json}: {exc.strerror}")

    stop = {"signal": 0}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    log = (lambda s: None) if args.quiet else (
        lambda s: (sys.stderr.write(f"{PROG}: {s}\n"), sys.stderr.flush()))

    from .checks import evaluate
    from .probe import Probe
    from .runner import CheckInterruptedError, NoDriverError, Runner

    t0 = time.monotonic()
    try:
        probe = Probe(args.node)
    except Exception as exc:  # noqa: BLE001 - rcl reports its errors as generic ones
        return fail(f"cannot initialise ROS: {exc}")
    try:
        runner = Runner(probe, exp, tol, ids, timeout=args.timeout,
                        command_timeout=args.command_timeout, log=log,
                        cancelled=lambda: bool(stop["signal"]))
        gathered = runner.run()
    except NoDriverError as exc:
        return fail(str(exc))
    except CheckInterruptedError:
        sys.stderr.write(f"{PROG}: interrupted (zero flow commanded; the driver may be left "
                         "inactive)\n")
        return 130
    finally:
        probe.close()
    results = evaluate(gathered, exp, tol, ids)
    duration = time.monotonic() - t0
    print(f"{PROG}: {args.node} against {', '.join(Path(f).name for f in exp.files)} "
          f"({duration:.1f} s)")
    print(table(results))
    if args.json:
        config = {"control_rate_hz": exp.control_rate, "files": list(exp.files),
                  "command_timeout_s": gathered.command_timeout,
                  "command_timeout_from": gathered.command_timeout_from,
                  "driver_parameters": gathered.driver_params,
                  "device_limits": asdict(exp.limits)}
        Path(args.json).write_text(document(results, node=args.node, config=config,
                                            tolerances=asdict(tol), duration=duration))
    return exit_code(results)


if __name__ == "__main__":
    raise SystemExit(main())
