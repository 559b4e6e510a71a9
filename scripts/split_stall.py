"""Measure how long a split stalls BagWriter.write (the recorder's receive path).

Writes N serialized 200-byte messages on 8 topics with the custom_data of a real bag
(node parameters), splitting every --max-bag-size bytes, and prints the median and longest
write() call that split, the 99.9th percentile of the others [ms], and how long close()
waits for the background thread (finishing files, metadata.yaml). Usage:

    python scripts/split_stall.py [--messages 150000] [--max-bag-size 250000] [--json]

The real-process figures (a recorder killed while splitting, the receive gaps at splits)
are printed by tests/bag/tools/test_recorder_faults.py.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from hpa_bag.reader import BagReader
from hpa_bag.writer import BagWriter

ROOT = Path(__file__).resolve().parents[1]


def measure(messages: int, max_bag_size: int) -> dict[str, float]:
    """Write the messages; return the stall figures [ms] and the number of splits."""
    info = BagReader(ROOT / "tests/golden/guide_circle_250ms").metadata or {}
    custom = dict(info.get("custom_data") or {})
    topics = [f"/t{i}" for i in range(8)]
    with tempfile.TemporaryDirectory() as tmp:
        w = BagWriter(Path(tmp) / "bag", max_bag_size=max_bag_size, custom_data=custom,
                      compression="zstd")
        for t in topics:
            w.add_topic(t, "std_msgs/msg/String")
        data = b"\x00\x01\x00\x00" + (196).to_bytes(4, "little") + bytes(range(196))
        split_times: list[float] = []
        other: list[float] = []
        files = 1
        for i in range(messages):
            t0 = time.perf_counter()
            w.write(topics[i % 8], data, 1_000_000 * i)
            dt = time.perf_counter() - t0
            n = len(w.relative_file_paths)
            if n != files:
                files = n
                split_times.append(dt)
            else:
                other.append(dt)
        t0 = time.perf_counter()
        w.close()
        close_s = time.perf_counter() - t0
    split_times.sort()
    other.sort()
    med = split_times[len(split_times) // 2] if split_times else 0.0
    return {"splits": files - 1, "split_write_median_ms": 1e3 * med,
            "split_write_max_ms": 1e3 * (split_times[-1] if split_times else 0.0),
            "other_write_p999_ms": 1e3 * other[int(0.999 * (len(other) - 1))],
            "close_ms": 1e3 * close_s}


def main(argv: list[str] | None = None) -> int:
    """Console entry point."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--messages", type=int, default=150000)
    p.add_argument("--max-bag-size", type=int, default=250_000)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    r = measure(a.messages, a.max_bag_size)
    print(json.dumps(r) if a.json else
          f"{r['splits']} splits: a write that splits takes {r['split_write_median_ms']:.2f} ms "
          f"(median; max {r['split_write_max_ms']:.1f} ms); other writes 99.9 % below "
          f"{r['other_write_p999_ms']:.3f} ms; close waits {r['close_ms']:.0f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
