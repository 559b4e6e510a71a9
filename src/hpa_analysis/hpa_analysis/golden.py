"""Golden bags: small lock-step recordings kept in the repository as regression references.

``scripts/make_golden.sh`` records each golden scenario with ``scripts/run_suite.sh
--record`` and then calls this module:

* ``python -m hpa_analysis.golden check BAG`` — exit 0 if the bag is a complete lock-step
  recording (node parameters stored; every sample 0 … N−1 of ``loop.duration`` has
  its three sensor messages, its ``controller_state`` and ``flow_command``, and, with
  guidance, its ``guidance_force``), else print what is missing and exit 1 (the script then
  records again: a recorder subscription can match a publisher a moment too late);
* ``python -m hpa_analysis.golden copy SRC DST [--keep TOPIC ...]`` — write DST with only the
  topics the replay and the report use (raw CDR bytes, recorded QoS, type hashes, schemas
  and ``custom_data`` kept), in larger chunks so it compresses better.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

from hpa_bag.reader import BagReader
from hpa_bag.writer import BagWriter

from .columns import topic_names
from .runconfig import resolve

__all__ = ["KEEP_ROLES", "check_golden", "copy_topics", "main"]

#: topics (roles under the namespace) a golden bag keeps
KEEP_ROLES = ("joint_states", "pressures", "handle_wrench", "controller_state", "flow_command",
              "guidance_force", "guidance_state", "ground_truth")


def check_golden(path: str | Path, namespace: str = "/hpa") -> list[str]:
    """Problems that keep ``path`` from being a golden bag (empty list: it is one)."""
    from hpa_ros.convert import sample_stamp_ns, time_to_ns

    reader = BagReader(path)
    try:
        rc = resolve(reader)
    except Exception as exc:  # noqa: BLE001 - any configuration problem disqualifies it
        return [f"no usable recorded parameters: {exc}"]
    problems = []
    if rc.mode != "lockstep":
        problems.append(f"timing.mode is {rc.mode!r}, not lockstep")
    tn = topic_names(namespace)
    roles = ["joint_states", "pressures", "handle_wrench", "flow_command"]
    if rc.kind != "none":
        roles.append("controller_state")
    if rc.run.loop.guidance:
        roles += ["guidance_force", "guidance_state"]
    loop = rc.run.loop
    want = {sample_stamp_ns(k, loop.rate) for k in range(loop.samples)}
    for role in roles:
        topic = tn[role]
        seen = {time_to_ns(m.msg.header.stamp) for m in reader.messages(topics=[topic])}
        lacking = sorted(want - seen)
        if lacking:
            problems.append(f"{topic}: {len(lacking)} of {loop.samples} samples missing (first stamp "
                            f"{lacking[0]} ns)")
    return problems


def copy_topics(src: str | Path, dst: str | Path, topics: Sequence[str],
                chunk_size: int = 1 << 20) -> dict:
    """Copy the given topics of ``src`` into a new bag ``dst`` (replaced if it exists).

    The copy is reproducible: messages are written in the order of their header stamps (ties
    in the order of ``topics``, then as recorded), with log and publish time set to the
    header stamp. A lock-step run's stamps and payloads are deterministic, its receive and
    publish times are not (they depend on scheduling), so two recordings of the same run
    give byte-identical golden bags. Messages without a header keep their recorded times.

    Parameters
    ----------
    src, dst : path-like
        Recorded bag; the golden bag to write.
    topics : sequence of str
        Topics to keep (those not in ``src`` are skipped).
    chunk_size : int
        MCAP chunk size [bytes].

    Returns
    -------
    dict
        The new bag's metadata.

    """
    from hpa_ros.convert import time_to_ns

    reader = BagReader(src)
    infos = reader.topics
    keep = [t for t in topics if t in infos]
    dst = Path(dst)
    if dst.exists():
        shutil.rmtree(dst)
    rows = []
    for i, raw in enumerate(reader.read_raw(topics=keep)):
        header = getattr(reader.deserialize(raw), "header", None)
        stamp = time_to_ns(header.stamp) if header is not None else None
        times = (stamp, stamp) if stamp is not None else (raw.log_time_ns, raw.publish_time_ns)
        rows.append(((times[0], keep.index(raw.topic), i), raw, times))
    rows.sort(key=lambda row: row[0])
    custom = dict((reader.metadata or {}).get("custom_data") or {})
    with BagWriter(dst, chunk_size=chunk_size, flush_interval=1e9, custom_data=custom) as out:
        for t in keep:
            info = infos[t]
            out.add_topic(t, info.type_name, qos_profiles=info.offered_qos_profiles or None,
                          type_hash=info.type_hash or None, schema_text=info.schema or None)
        for _, raw, (log_ns, publish_ns) in rows:
            out.write(raw.topic, raw.data, log_ns, publish_ns)
    return BagReader(dst).metadata or {}


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hpa_analysis.golden check|copy ...`` (see the module docstring)."""
    p = argparse.ArgumentParser(prog="python -m hpa_analysis.golden", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("check", help="is BAG a complete lock-step recording?")
    c.add_argument("bag")
    c.add_argument("--namespace", default="/hpa")
    cp = sub.add_parser("copy", help="copy the replay/report topics of SRC into DST")
    cp.add_argument("src")
    cp.add_argument("dst")
    cp.add_argument("--namespace", default="/hpa")
    cp.add_argument("--keep", nargs="+", metavar="TOPIC", help="topics to keep (default: the "
                    "sensor, controller and guidance topics)")
    a = p.parse_args(argv)
    if a.cmd == "check":
        problems = check_golden(a.bag, a.namespace)
        for line in problems:
            print(f"golden: {a.bag}: {line}", file=sys.stderr)
        return 1 if problems else 0
    tn = topic_names(a.namespace)
    topics = a.keep or [tn[r] for r in KEEP_ROLES]
    info = copy_topics(a.src, a.dst, topics)
    size = sum(f.stat().st_size for f in Path(a.dst).glob("*.mcap"))
    print(f"golden: wrote {a.dst} ({info.get('message_count', 0)} messages, {size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
