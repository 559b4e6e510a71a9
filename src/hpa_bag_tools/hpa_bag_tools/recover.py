"""``hpa-recover``: the command line of :func:`hpa_bag.recover.recover_bag`.

Usage::

    hpa-recover BAGDIR_OR_MCAP [-o OUTPUT_DIR] [--force] [--no-backup] [--json]

A file that lacks its summary/footer (writer killed, disk full, power loss) is rewritten from
its complete records as a fully indexed file (the damaged one kept as ``<file>.truncated``
unless ``--no-backup``), and ``metadata.yaml`` is rebuilt from all the files of the bag.
"""

from __future__ import annotations

import argparse
import json
import sys

from hpa_bag.errors import BagError
from hpa_bag.recover import recover_bag

from .cli import one_line as _one_line


def main(argv: list[str] | None = None) -> int:
    """Run ``hpa-recover``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 when every file is readable afterwards and the bag holds a message,
        1 otherwise (a file that could not be rewritten, or nothing recovered at all).

    """
    parser = argparse.ArgumentParser(
        prog="hpa-recover",
        description="Rewrite truncated/unindexed MCAP files of a bag as valid indexed files "
        "and rebuild metadata.yaml.",
    )
    parser.add_argument("bag", help="bag directory or .mcap file")
    parser.add_argument("-o", "--output", help="write the recovered bag to this directory")
    parser.add_argument("--force", action="store_true", help="rewrite complete files too")
    parser.add_argument(
        "--no-backup", action="store_true", help="do not keep damaged originals (*.truncated)"
    )
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    args = parser.parse_args(argv)
    try:
        result = recover_bag(args.bag, args.output, force=args.force, backup=not args.no_backup)
    except (BagError, OSError) as exc:
        print(f"hpa-recover: {_one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        print(f"hpa-recover: unexpected error: {type(exc).__name__}: {_one_line(exc)}",
              file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        for f in result.files:
            if f.status == "ok":
                print(f"hpa-recover: {f.path}: complete, {f.messages} messages (kept)")
            elif f.status == "recovered":
                print(
                    f"hpa-recover: {f.path}: recovered {f.messages} messages from "
                    f"{f.chunks} chunks ({f.bytes_used} of {f.bytes_total} bytes; {f.stopped})"
                )
            else:
                print(f"hpa-recover: {f.path}: FAILED: {f.stopped}")
        print(
            f"hpa-recover: done, {result.messages} messages in {len(result.files)} files, "
            f"{result.recovered_messages} recovered; metadata.yaml written to {result.bag}"
        )
    if result.messages == 0 and not args.json:
        print(f"hpa-recover: nothing recovered: no complete message in {result.bag}",
              file=sys.stderr)
    sys.stdout.flush()
    return 0 if result.messages and all(f.status != "failed" for f in result.files) else 1


if __name__ == "__main__":
    sys.exit(main())
