"""``hpa-bench``: the benchmark suite (never a test; its figures go to docs/benchmarks.md).

``hpa-bench`` alone measures the core (``hpa_tools.core_bench``: plant period, compiled and Python
reference, sensors, controller steps, offline simulator). ``hpa-bench --suite`` adds the node
suite, each figure beside its floor measured in the same run, interleaved, ``--repeat`` times:

* real time at 1 kHz: the bare three-process rclpy loop (``hpa_procs.bench_floor``: toy plant,
  toy controller answering each sample, toy guidance; the suite's messages, QoS and
  executor) against the suite with the recorder (``hpa-suite --mode realtime --record``)
  and against the in-process loop with the recorder (``--in-process``);
* lock-step: a bare ping-pong (toy plant and controller) with a raw recording subscriber
  against the suite with the recorder;
* the recorder's write path on the suite's own messages (raw CDR as the recorder takes
  them, and ``write_message`` with the serialization).

The suite's figures are read back from the ``/diagnostics`` the nodes published into the
recorded bag. ``--write docs/benchmarks.md`` rewrites the measured sections of that file and
keeps the sections written by hand (an analysis, the sweep section of
``scripts/bench_sweep.py``) as they are.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hpa_bag_tools.cli import bad_numbers
from hpa_core.wire import CONTROLLER_LOOP_STATUS, PLANT_LOOP_STATUS, RIG_AGE_KEYS

__all__ = ["main"]


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _json_line(text: str) -> dict:
    for line in reversed(text.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError(f"no JSON line in:\n{text[-2000:]}")


def floor(mode: str, duration: float, domain: int, recorder: bool = False,
          guidance: bool = True) -> dict:
    """One run of the bare loop; the toy plant's figures plus the others' CPU per sample."""
    env = _env(domain)
    exe = [sys.executable, "-m", "hpa_procs.bench_floor"]
    roles = ["controller", *(["guidance"] if guidance else []), *(["recorder"] if recorder else [])]
    others = [subprocess.Popen([*exe, r, "--mode", mode, "--duration", str(duration)], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
              for r in roles]
    try:
        plant = subprocess.run([*exe, "plant", "--mode", mode, "--duration", str(duration)],
                               env=env, capture_output=True, text=True, timeout=duration + 120)
        out = _json_line(plant.stdout)
        for r, p in zip(roles, others, strict=True):
            so, _ = p.communicate(timeout=duration + 120)
            out[f"{r}_cpu_per_sample_us"] = _json_line(so)["cpu_per_sample_us"]
    finally:
        for p in others:
            if p.poll() is None:
                p.kill()
    return out


def _diagnostics(bag: Path) -> dict[str, list[dict[str, str]]]:
    from hpa_bag.reader import read_messages

    stats: dict[str, list[dict[str, str]]] = {}
    for m in read_messages(bag, topics=["/diagnostics"]):
        for st in m.msg.status:
            d = {kv.key: kv.value for kv in st.values}
            d["_message"] = st.message
            stats.setdefault(st.name, []).append(d)
    return stats


def _series(rows: list[dict[str, str]], key: str) -> list[float]:
    out = []
    for r in rows:
        try:
            out.append(float(r[key]))
        except (KeyError, ValueError):
            pass
    return out


def suite(mode: str, duration: float, domain: int, in_process: bool = False) -> dict:
    """One run of the node suite with the recorder, figures from its /diagnostics."""
    tmp = Path(tempfile.mkdtemp(prefix="hpa-bench."))
    bag = tmp / "bag"
    cmd = ["hpa-suite", "amplify_sine", "--mode", mode, "--record", str(bag),
           "--domain", str(domain), *(["--in-process"] if in_process else []), "--",
           "-p", f"loop.duration:={duration}", "-p", "timing.diagnostics_period:=0.5"]
    t0 = time.monotonic()
    p = subprocess.run(cmd, env=_env(domain), capture_output=True, text=True,
                       timeout=duration * 20 + 180)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stderr[-3000:]}")
    stats = _diagnostics(bag)
    plant = [r for r in stats.get(PLANT_LOOP_STATUS, []) if r.get("_message") != "scenario finished"
             and float(r.get("rate achieved [Hz]", 0) or 0) > 0]
    plant_mid = plant[1:-1] or plant
    ctrl = [r for r in stats.get(CONTROLLER_LOOP_STATUS, [])
            if float(r.get("rate achieved [Hz]", 0) or 0) > 0]
    last = stats[PLANT_LOOP_STATUS][-1]
    ages = [float(last.get(k, 0)) for k in RIG_AGE_KEYS]
    rate = _series(plant_mid, "rate achieved [Hz]")
    out = {
        "mode": mode + (" in-process" if in_process else ""),
        "rate_hz": statistics.median(rate) if rate else 0.0,
        "latency_p50_ms": statistics.median(_series(plant_mid, "latency p50 [ms]") or [0.0]),
        "latency_p99_ms": statistics.median(_series(plant_mid, "latency p99 [ms]") or [0.0]),
        "age0_fraction": ages[0] / sum(ages) if sum(ages) else 1.0,
        "plant_cpu_per_sample_us": statistics.median(
            _series(plant_mid, "process CPU per sample [us]") or [0.0]),
        "controller_cpu_per_sample_us": statistics.median(
            _series(ctrl[1:-1] or ctrl, "process CPU per sample [us]") or [0.0]),
        "late_ticks": float(last.get("late ticks", 0)),
        "missed_ticks": float(last.get("missed ticks", 0)),
        "ticks": float(last.get("ticks", 0)),
        "wall_s": wall,
    }
    shutil.rmtree(tmp, ignore_errors=True)
    return out


def recorder_throughput(seconds: float = 2.0) -> dict:
    """Messages per second through the bag writer on the suite's own messages."""
    from hpa_bag.writer import BagWriter
    from rclpy.serialization import serialize_message

    from hpa_bag import cdr

    from .bench_messages import suite_messages
    from .bench_recorder import TOPICS

    msgs = suite_messages(TOPICS)
    raw = [(t, serialize_message(x)) for t, x in msgs]
    res = {}
    tmp = Path(tempfile.mkdtemp(prefix="hpa-bench-rec."))
    try:
        for name, fn in (("raw_write", None), ("write_message", None)):
            w = BagWriter(tmp / name)
            for t, x in msgs:
                w.write_message(t, x, 0)
            n = 0
            t0 = time.perf_counter()
            ns = 1
            while time.perf_counter() - t0 < seconds:
                for (t, x), (_, data) in zip(msgs, raw, strict=True):
                    ns += 1
                    if name == "raw_write":
                        w.write(t, data, ns, ns)
                    else:
                        w.write_message(t, x, ns, ns)
                n += len(msgs)
                w.flush_if_due()
            w.close()
            res[f"{name}_msg_per_s"] = n / (time.perf_counter() - t0)
            del fn
        t0 = time.perf_counter()
        for _ in range(2000):
            for _, x in msgs:
                serialize_message(x)
        res["serialize_us"] = 1e6 * (time.perf_counter() - t0) / (2000 * len(msgs))
        t0 = time.perf_counter()
        for _ in range(2000):
            for _, x in msgs:
                cdr.serialized_length(x)
        res["exact_length_us"] = 1e6 * (time.perf_counter() - t0) / (2000 * len(msgs))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return res


def _med(xs: list[float]) -> tuple[float, float, float]:
    return statistics.median(xs), min(xs), max(xs)


def _fmt(xs: list[float], nd: int = 2) -> str:
    m, lo, hi = _med(xs)
    return f"{m:.{nd}f} ({lo:.{nd}f}–{hi:.{nd}f})"


def run_suite(repeat: int, duration: float, domain: int, log=print) -> dict:
    """Every measurement, interleaved, ``repeat`` times."""
    from hpa_tools.core_bench import measure

    res: dict = {"core": [], "floor_rt": [], "suite_rt": [], "inproc_rt": [], "floor_ls": [],
                 "suite_ls": []}
    res["loadavg_before"] = os.getloadavg()
    for r in range(repeat):
        log(f"[hpa-bench] round {r + 1}/{repeat}: core")
        res["core"].append(measure())
        for key, fn in (("floor_rt", lambda: floor("realtime", duration, domain)),
                        ("suite_rt", lambda: suite("realtime", duration, domain)),
                        ("inproc_rt", lambda: suite("realtime", duration, domain, True)),
                        ("floor_ls", lambda: floor("lockstep", duration, domain, recorder=True,
                                                   guidance=False)),
                        ("suite_ls", lambda: suite("lockstep", duration, domain))):
            log(f"[hpa-bench] round {r + 1}/{repeat}: {key}")
            res[key].append(fn())
            log(f"[hpa-bench]   {json.dumps(res[key][-1])}")
    log("[hpa-bench] recorder write path")
    res["recorder"] = recorder_throughput()
    log("[hpa-bench] recorder end to end (publisher process -> DDS -> hpa-record)")
    from .bench_recorder import ladder

    res["recorder_e2e"] = ladder([10000, 20000, 30000, 40000, 60000], 3.0, domain,
                                 serialize=True, log=log)
    res["loadavg_after"] = os.getloadavg()
    res["machine"] = {"python": platform.python_version(), "machine": platform.machine(),
                      "cpus": os.cpu_count(), "processor": _cpu_model()}
    res["repeat"], res["duration"] = repeat, duration
    return res


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def markdown(res: dict) -> str:
    """The measured sections of docs/benchmarks.md."""
    core = res["core"]

    def c(key: str, scale: float = 1.0) -> list[float]:
        return [scale * float(x[key]) for x in core]

    def col(run: str, key: str) -> list[float]:
        return [float(x[key]) for x in res[run]]

    def ratio(a: str, b: str, key: str) -> list[float]:
        return [float(x[key]) / float(y[key]) if float(y[key]) else float("nan")
                for x, y in zip(res[a], res[b], strict=True)]

    la, lb = res["loadavg_before"], res["loadavg_after"]
    mach = res["machine"]
    L = [
        "# Benchmarks",
        "",
        f"Written by `hpa-bench --suite --repeat {res['repeat']} --duration {res['duration']:g} "
        "--write docs/benchmarks.md`; never asserted in tests. Machine: "
        f"{mach['cpus']} cores ({mach['processor']}), Python {mach['python']}, "
        f"{mach['machine']}, shared with other developers' jobs: load average "
        f"{la[0]:.2f} / {la[1]:.2f} / {la[2]:.2f} (1, 5, 15 min) before the run and "
        f"{lb[0]:.2f} / {lb[1]:.2f} / {lb[2]:.2f} after. With a load above the core count the "
        "absolute figures are the machine's, not the code's: read the ratios to the floor, "
        "measured in the same run, interleaved round by round. Figures are the median over "
        f"{res['repeat']} rounds, (min–max) beside it.",
        "",
        "## Core (`hpa-bench`)",
        "",
        "| what | median (min–max) | target |",
        "|---|---|---|",
        f"| plant, one 1 ms control period (4 RK4 substeps), compiled kernel [µs] | "
        f"{_fmt(c('plant_period_us'), 1)} | ≤ 20 |",
        f"| the same, readable Python reference (`Plant.advance_reference`) [µs] | "
        f"{_fmt(c('plant_period_python_us'), 0)} | |",
        f"| sensor sampling (noise, quantization) [µs] | {_fmt(c('sensors_us'), 1)} | |",
        f"| passive controller step, compiled kernel (passivity layer on, not acting) [µs] | "
        f"{_fmt(c('controller_step_us'), 1)} | ≤ 15 |",
        f"| the same inside guide_circle with 3 samples of delay, the layer acting on "
        f"{_fmt(c('controller_step_layer_acting_active', 100.0), 0)} % of samples [µs] | "
        f"{_fmt(c('controller_step_layer_acting_us'), 1)} | ≤ 15 |",
        f"| the same run, pressures led by the delay (`controller.pressure_lead` "
        f"{c('controller_step_layer_acting_led_lead_ms')[0]:.3g} ms; layer "
        f"acting on {_fmt(c('controller_step_layer_acting_led_active', 100.0), 0)} %) [µs] | "
        f"{_fmt(c('controller_step_layer_acting_led_us'), 1)} | ≤ 15 |",
        f"| the same run, layer off [µs] | {_fmt(c('controller_step_delayed_layer_off_us'), 1)} "
        "| |",
        f"| the same, readable Python reference (`step_reference`) [µs] | "
        f"{_fmt(c('controller_step_python_us'), 1)} | |",
        f"| passive controller step with the storage function W, compiled [µs] | "
        f"{_fmt(c('controller_step_with_W_us'), 1)} | |",
        f"| the same, readable Python reference [µs] | "
        f"{_fmt(c('controller_step_with_W_python_us'), 0)} | |",
        f"| storage function W alone (the fluid terms of (30)), compiled [µs] | "
        f"{_fmt(c('storage_W_us'), 1)} | |",
        f"| the same, readable numpy reference [µs] | {_fmt(c('storage_W_python_us'), 0)} | |",
        f"| direct-force baseline step [µs] | {_fmt(c('baseline_step_us'), 1)} | |",
        f"| offline simulator, amplify_sine, without W [× real time] | "
        f"{_fmt(c('simulator_real_time_factor'), 1)} | |",
        f"| offline simulator, amplify_sine, with W (what `hpa-sim` runs) [× real time] | "
        f"{_fmt(c('simulator_real_time_factor_with_W'), 1)} | ≥ 30 |",
        "",
        "## Real time at 1 kHz: the suite beside the bare loop",
        "",
        "Bare loop: `hpa_procs.bench_floor` (toy plant, toy controller answering each sample with "
        "flow_command and a 30-value controller_state, toy guidance; the suite's messages, QoS "
        "and EventsExecutor). Suite: `hpa-suite amplify_sine --mode realtime --record` "
        "(plant, controller, recorder); in-process: the same with `--in-process` (controller "
        "inside the plant process, `plant.in_process`). Ratios are per round (suite ÷ floor of "
        "the same round).",
        "",
        "| figure | bare loop | suite + recorder | ratio | in-process + recorder | ratio | target |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = [
        ("rate [Hz]", "rate_hz", 0, ""),
        ("ticks applying the answer to the previous sample", "age0_fraction", 3,
         "suite ≥ 0.9 × bare"),
        ("state→command latency p50 [ms]", "latency_p50_ms", 2, "≤ 1.1 × bare"),
        ("state→command latency p99 [ms]", "latency_p99_ms", 2, "≤ 1.5 × bare"),
    ]
    for label, key, nd, target in rows:
        L.append(f"| {label} | {_fmt(col('floor_rt', key), nd)} | {_fmt(col('suite_rt', key), nd)} "
                 f"| {_fmt(ratio('suite_rt', 'floor_rt', key))} | "
                 f"{_fmt(col('inproc_rt', key), nd)} | {_fmt(ratio('inproc_rt', 'floor_rt', key))} "
                 f"| {target} |")
    L.append(f"| plant CPU per sample [µs] | {_fmt(col('floor_rt', 'cpu_per_sample_us'), 0)} | "
             f"{_fmt(col('suite_rt', 'plant_cpu_per_sample_us'), 0)} | | "
             f"{_fmt(col('inproc_rt', 'plant_cpu_per_sample_us'), 0)} | | |")
    L.append(f"| controller CPU per sample [µs] | "
             f"{_fmt(col('floor_rt', 'controller_cpu_per_sample_us'), 0)} | "
             f"{_fmt(col('suite_rt', 'controller_cpu_per_sample_us'), 0)} | | (in the plant) | | |")
    on_time = [(x["ticks"] - x["late_ticks"]) / (x["ticks"] + x["missed_ticks"])
               if x["ticks"] else 0.0 for x in res["inproc_rt"]]
    L += [f"| in-process ticks on time (neither late nor missed) | | | | {_fmt(on_time, 3)} | | "
          "≥ 0.99 |", ""]
    L += [
        "## Lock-step: the suite beside a bare ping-pong",
        "",
        "Bare: toy plant and toy controller in lock-step (the next sample only after the "
        "answer) with a raw recording subscriber on every topic. Suite: `hpa-suite "
        "amplify_sine --mode lockstep --record`.",
        "",
        "| figure | bare ping-pong + raw subscriber | suite + recorder | ratio | target |",
        "|---|---|---|---|---|",
        f"| samples per second (= 1000 × real-time factor) | {_fmt(col('floor_ls', 'rate_hz'), 0)} "
        f"| {_fmt(col('suite_ls', 'rate_hz'), 0)} | {_fmt(ratio('suite_ls', 'floor_ls', 'rate_hz'))} "
        "| ≥ 0.8 |",
        "",
    ]
    rec = res["recorder"]
    L += [
        "## Recorder write path",
        "",
        "The suite's own messages (joint_states, pressures, handle_wrench, controller_state, "
        "flow_command in turn) into an MCAP bag (`hpa_bag.writer.BagWriter`, zstd chunks), "
        "one process, for 2 s each:",
        "",
        "| path | msg/s | target |",
        "|---|---|---|",
        f"| raw CDR, as `hpa-record` takes them (`BagWriter.write`) | "
        f"{rec['raw_write_msg_per_s']:.0f} | ≥ 20 000 |",
        f"| `write_message` (serialization and exact-length trim included) | "
        f"{rec['write_message_msg_per_s']:.0f} | ≥ 20 000 |",
        "",
        f"Per message: `serialize_message` {rec['serialize_us']:.1f} µs, the exact CDR length "
        f"walk of `hpa_bag.cdr` {rec['exact_length_us']:.1f} µs.",
        "",
    ]
    e2e = res.get("recorder_e2e")
    if e2e:
        L += [
            "End to end (`python -m hpa_analysis.bench_recorder --serialize`): a publisher "
            "process publishes the same five messages in turn (rclpy serializes each one) at "
            f"a fixed total rate for {e2e['seconds']:g} s; `hpa-record` records them in its "
            "own process. Zero loss: every message published is in the bag, and the "
            "recorder counts no drop, no DDS loss and no sequence gap.",
            "",
            "| target [msg/s] | published at [msg/s] | missing | dropped / lost in DDS / "
            "sequence gaps | zero loss |",
            "|---|---|---|---|---|",
        ]
        for row in e2e["rows"]:
            c = row["recorder_counters"]
            L.append(f"| {row['target_rate']:.0f} | {row['publish_rate']:.0f} | "
                     f"{row['missing']} | {c['dropped']} / {c['lost_dds']} / "
                     f"{c['sequence_gaps']} | {'yes' if row['zero_loss'] else 'no'} |")
        L += ["", f"Highest rate with zero loss: {e2e['zero_loss_max_msg_per_s']:.0f} msg/s "
              "(target ≥ 20 000).", ""]
    return "\n".join(L)


def write_doc(path: Path, measured: str, analysis: str = "") -> None:
    """Replace the measured part of ``path``; keep every section written by hand.

    The measured part is the file's start up to its first ``## `` section that ``measured``
    does not produce (a hand-written analysis, the sweep section): that one and all after it
    are kept as they are.
    """
    old = path.read_text() if path.exists() else ""
    ours = {ln for ln in measured.splitlines() if ln.startswith("## ")}
    tail, at = "", 0
    for ln in old.splitlines(keepends=True):
        if ln.startswith("## ") and ln.rstrip("\n") not in ours:
            tail = old[at:]
            break
        at += len(ln)
    path.write_text(measured + ("\n" + analysis if analysis else "") + "\n" + tail)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hpa-bench``."""
    ap = argparse.ArgumentParser(prog="hpa-bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", action="store_true", help="also the node suite against its floor")
    ap.add_argument("--repeat", type=int, default=3, help="rounds of the suite (default 3)")
    ap.add_argument("--duration", type=float, default=5.0, help="seconds per run (default 5)")
    ap.add_argument("--domain", type=int, default=(os.getpid() % 100) + 120)
    ap.add_argument("--write", metavar="FILE", help="write the markdown tables into FILE "
                    "(keeps its sections written by hand)")
    ap.add_argument("--analysis", metavar="FILE", help="markdown inserted after the tables")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    bad = bad_numbers(a, [("--duration", "duration", 0, True), ("--repeat", "repeat", 1, False)])
    if bad:
        print(f"hpa-bench: {bad}", file=sys.stderr)
        return 2
    if not a.suite:
        from hpa_tools.core_bench import bench_main

        return bench_main(["--json"] if a.json else [])
    try:
        res = run_suite(a.repeat, a.duration, a.domain,
                        log=lambda s: (sys.stderr.write(s + "\n"), sys.stderr.flush()))
    except subprocess.TimeoutExpired as exc:
        cmd = " ".join(str(c) for c in exc.cmd[-5:]) if isinstance(exc.cmd, list) else exc.cmd
        print(f"hpa-bench: '{cmd}' did not finish within {exc.timeout:g} s (a saturated "
              "machine, or its DDS peers never matched); no figures written", file=sys.stderr)
        return 1
    if a.json:
        print(json.dumps(res))
    md = markdown(res)
    if a.write:
        analysis = Path(a.analysis).read_text() if a.analysis else ""
        write_doc(Path(a.write), md, analysis)
        sys.stderr.write(f"[hpa-bench] wrote {a.write}\n")
    elif not a.json:
        print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
