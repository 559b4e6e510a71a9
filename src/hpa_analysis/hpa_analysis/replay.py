"""``hpa-replay-check``: drive the controller from a recorded bag and compare its outputs.

The bag's sensor samples (``joint_states``, ``pressures``, ``handle_wrench``, and
``guidance_force`` when the run had guidance) are fed to the controller again and its
answers are compared with the recorded ``flow_command`` and ``controller_state``, sample by
sample (matched by header stamp) and field by field.

``--mode core`` (default)
    The core controller (``hpa_core.setup_run.make_controller``) is stepped in-process by
    the controller node's own objects: the bag's messages, in log order, go through the
    node's sample assembler (``hpa_ros.assembler.SampleAssembler``: input checks, pairing by
    stamp, F_guide chosen as the node chooses it: lock-step with guidance the
    ``guidance_force`` of the same stamp, otherwise the latest one received, zero when it
    answered none of the last ``timing.guidance_loss_periods`` samples, when none came or
    when the scenario has no guidance; the physical range checks of the rig), and each
    sample through the control step of ``hpa_core.control_loop.ControlLoop``. The result
    must be **bit-exact** (default ``--tolerance 0``: every double compared bit for bit).
``--mode ros``
    The real ``hpa-controller`` is started (same parameters, ``timing.mode:=lockstep`` so it
    answers every sample in stamp order, in a private namespace ``/hpa_replay_<pid>`` so it
    cannot disturb a running suite) and ``hpa-play`` publishes the bag's sensor topics to
    it; the answers are collected and compared within ``--tolerance`` (default 1e-9 of each
    field's largest recorded magnitude; see docs/report.md for the justification).

Samples: in a lock-step bag every sample with a complete set of inputs; in a real-time bag
the samples the recorded controller answered (the stamps of its ``controller_state``).

Exit status: 0 the outputs agree; 1 they differ (the first difference is printed: sample
index, stamp, field, recorded and replayed values) or the replayed controller did not answer
every sample; 2 the check could not run (bad arguments, configuration, incomplete inputs,
nothing to compare, node start failure, interrupted by SIGINT/SIGTERM).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hpa_bag.errors import BagError
from hpa_bag.reader import BagReader
from hpa_bag_tools.cli import bad_numbers, install_stop_handlers, one_line

from .replay_compare import Comparison, Mismatch, _json_num, compare
from .replay_inputs import (
    DEFAULT_ROS_TOLERANCE,
    SENSORS,
    ReplayError,
    ReplayInputs,
    assemble,
    inp_topic,
    read_inputs,
    sample_sequence,
)
from .replay_run import core_replay, ros_replay
from .runconfig import (
    ResolvedRun,
    add_config_arguments,
    detect_mode,
    resolve,
)

__all__ = ["ReplayInputs", "Comparison", "read_inputs", "assemble", "core_replay", "ros_replay",
           "compare", "main", "DEFAULT_ROS_TOLERANCE", "Mismatch", "ReplayError", "SENSORS",
           "inp_topic", "sample_sequence"]

# ---------------------------------------------------------------------------- CLI ----------
def build_parser() -> argparse.ArgumentParser:
    """Return the ``hpa-replay-check`` argument parser."""
    p = argparse.ArgumentParser(
        prog="hpa-replay-check",
        description="Drive the controller from a recorded bag and compare its outputs with the "
                    "recorded /hpa/flow_command and /hpa/controller_state. Exit 0: equal; 1: "
                    "they differ; 2: the check could not run.")
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("--mode", choices=("core", "ros"), default="core",
                   help="core: step hpa_core's controller in-process (bit-exact); ros: run the "
                        "hpa-controller node and hpa-play the bag to it (default core)")
    p.add_argument("--tolerance", type=float, default=None, metavar="REL",
                   help="allowed |replayed - recorded| relative to each field's largest recorded "
                        f"|value| (default: 0 = bit-exact for core, {DEFAULT_ROS_TOLERANCE:g} for "
                        "ros)")
    add_config_arguments(p)
    p.add_argument("--timing-mode", choices=("lockstep", "realtime"),
                   help="timing mode of the recorded run (default: recorded parameter, else "
                        "detected from the stamps)")
    p.add_argument("--rate", type=float, default=0.5,
                   help="ros mode: hpa-play --rate (0.5: leaves the node time to answer every "
                        "sample on a loaded machine)")
    p.add_argument("--timeout", type=float, default=60.0,
                   help="ros mode: max wait for the node's answers after the playback [s]")
    p.add_argument("--domain", type=int, help="ros mode: ROS_DOMAIN_ID of the replay processes")
    p.add_argument("--logs", metavar="DIR", help="ros mode: keep node and player logs here")
    p.add_argument("--max-print", type=int, default=10, help="differences printed (10)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    return p


def _result_json(args: Any, rc: ResolvedRun | None, mode: str | None, cmp: Comparison | None,
                 inp: ReplayInputs | None, error: str | None) -> dict[str, Any]:
    out: dict[str, Any] = {"bag": str(args.bag), "mode": args.mode, "timing_mode": mode,
                           "passed": bool(cmp is not None and cmp.passed and error is None),
                           "error": error}
    if rc is not None:
        out.update(config_source=rc.source, controller_kind=rc.kind)
    if inp is not None:
        out["inputs_rejected"] = dict(inp.rejected)
        out["duplicates_differing"] = inp.duplicates_differing
        out["cut_at_ns"] = inp.cut_at  # the bag ends inside this sample (None: it does not)
    if cmp is not None:
        first = cmp.mismatches[0] if cmp.mismatches else None
        out.update(
            tolerance=cmp.tolerance, samples=cmp.samples, compared_states=cmp.compared_states,
            compared_flows=cmp.compared_flows, recorded_missing=cmp.recorded_missing,
            replay_missing=cmp.replay_missing, mismatched_values=cmp.n_mismatched_values,
            max_rel_diff=_json_num(cmp.max_rel_diff),
            first_mismatch=(first.as_dict(cmp.scales.get(f"{first.topic}.{first.field}"))
                            if first else None),
            fields_differing={k: {**v, "max_abs_diff": _json_num(v["max_abs_diff"])}
                              for k, v in cmp.per_field.items()})
    return out


def _print_text(cmp: Comparison, max_print: int, stream: Any) -> None:
    w = stream.write
    w(f"hpa-replay-check: {cmp.samples} samples, {cmp.compared_states} controller_state and "
      f"{cmp.compared_flows} flow_command messages compared, tolerance "
      f"{'bit-exact' if cmp.tolerance == 0 else f'{cmp.tolerance:g} x field scale'}\n")
    if cmp.recorded_missing:
        w(f"  {cmp.recorded_missing} samples have no recorded output (not compared)\n")
    if cmp.replay_missing:
        w(f"  FAIL: the replayed controller did not answer {cmp.replay_missing} samples "
          f"(first: sample {cmp.replay_missing_first})\n")
    if cmp.n_mismatched_values:
        m = cmp.mismatches[0]
        scale = cmp.scales.get(f"{m.topic}.{m.field}", 0.0)
        rel = f", {m.abs_diff / scale:.3g} of the field's scale {scale:.6g}" if scale else ""
        where = (f"  FAIL: outputs first differ at sample {m.index} (stamp {m.stamp_ns} ns = "
                 f"{m.stamp_ns / 1e9:.6f} s), {m.topic}")
        if m.field == "<message>":
            w(f"{where}: recorded, but the replayed controller published none\n")
        elif m.recorded is None or m.replayed is None:
            side = "recorded" if m.recorded is None else "replayed"
            w(f"{where} field {m.field}: missing in the {side} message\n")
        else:
            w(f"{where} field {m.field}: recorded {m.recorded!r}, replayed {m.replayed!r}, "
              f"difference {m.abs_diff:.6g}{rel}\n")
        w(f"  {cmp.n_mismatched_values} differing values in {len(cmp.per_field)} fields "
          "(field: count, first sample, max |diff|):\n")
        for name, pf in sorted(cmp.per_field.items(), key=lambda kv: kv[1]["first_index"])[:max_print]:
            w(f"    {name}: {pf['count']}, first at sample {pf['first_index']} "
              f"({pf['first_stamp_ns']} ns), max {pf['max_abs_diff']:.6g}\n")
    if cmp.passed:
        how = "bit-exact" if cmp.tolerance == 0 else f"max deviation {cmp.max_rel_diff:.3g} of scale"
        w(f"hpa-replay-check: OK ({how})\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hpa-replay-check``; see the module docstring for the exit status."""
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    stop = install_stop_handlers()
    human = sys.stderr if args.json else sys.stdout
    rc = inp = cmp = None
    mode = None
    error = None
    code = 2
    try:
        from hpa_core.params import ConfigError

        bad = bad_numbers(args, [("--tolerance", "tolerance", 0, False), ("--rate", "rate", 0, True),
                                 ("--timeout", "timeout", 0, True),
                                 ("--max-print", "max_print", 0, False)])
        if bad:
            raise ReplayError(bad)
        try:
            reader = BagReader(args.bag)
            rc = resolve(reader, scenario=args.scenario, params_files=args.params_file,
                         overrides=args.param)
        except (ConfigError, FileNotFoundError, ValueError, OSError, RuntimeError) as exc:
            raise ReplayError(str(exc)) from exc
        for note in rc.notes:
            human.write(f"hpa-replay-check: note: {note}\n")
        inp = read_inputs(reader, args.namespace, progress=False if args.json else None)
        if not inp.samples:
            raise ReplayError(f"no sensor samples under {args.namespace} in {args.bag}")
        mode = args.timing_mode or rc.mode or detect_mode(sorted(inp.samples), rc.control_rate)
        assemble(inp, rc, mode)
        if args.mode == "core":
            tol = 0.0 if args.tolerance is None else args.tolerance
            seq, replayed = core_replay(inp, rc, mode)
        else:
            tol = DEFAULT_ROS_TOLERANCE if args.tolerance is None else args.tolerance
            seq, replayed = ros_replay(
                reader, inp, rc, mode, rate=args.rate, namespace=args.namespace,
                timeout=args.timeout, stop=stop, domain=args.domain,
                log_dir=Path(args.logs) if args.logs else None,
                log=lambda m: human.write(f"hpa-replay-check: {m}\n"))
        if inp.cut_at is not None:
            human.write(f"hpa-replay-check: note: the bag ends inside the sample stamped "
                        f"{inp.cut_at} ns (its inputs are incomplete and nothing complete "
                        "follows: a recorder stopped hard); replayed up to the sample before\n")
        if stop.stop:
            raise ReplayError("interrupted")
        cmp = compare(seq, replayed, inp, tol)
        if cmp.compared_states + cmp.compared_flows == 0 and not cmp.replay_missing:
            raise ReplayError("nothing to compare: the bag has no recorded controller_state or "
                              "flow_command for the replayed samples")
        _print_text(cmp, args.max_print, human)
        code = 0 if cmp.passed else 1
    except ReplayError as exc:
        error = str(exc)
        human.write(f"hpa-replay-check: error: {exc}\n")
        code = 2
    except (BagError, OSError) as exc:
        error = one_line(exc)
        human.write(f"hpa-replay-check: error: {error}\n")
        code = 2
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        error = f"unexpected error: {type(exc).__name__}: {one_line(exc)}"
        human.write(f"hpa-replay-check: {error}\n")
        code = 2
    if args.json:
        print(json.dumps(_result_json(args, rc, mode, cmp, inp, error), sort_keys=True))
    human.flush()
    return code


if __name__ == "__main__":
    sys.exit(main())
