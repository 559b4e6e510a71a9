"""Where the points run: in this process, on a local process pool, or on a Dask cluster.

Every engine calls the same :func:`hpa_sweep.worker.run_point` on the same payloads, so the
numbers do not depend on the engine; only the completion order and the wall times do. Each
engine yields the result rows as points finish; closing the generator (or an interrupt)
cancels what has not started and stops the local workers.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator, Sequence
from typing import Any

from .worker import run_point

__all__ = ["serial", "pool", "dask", "EngineError"]


class EngineError(RuntimeError):
    """The engine cannot run (no scheduler, a lost worker pool); the message is one line."""


def serial(payloads: Sequence[dict[str, Any]]) -> Iterator[dict[str, Any]]:
    """Run the points one after the other in this process."""
    for p in payloads:
        yield run_point(p)


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group: the parent handles it and stops the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # a forked worker inherits hpa-sweep's SIGTERM handler (it raises, for the parent's
    # clean stop); the parent terminates the workers with SIGTERM, so there it would print a
    # traceback: a worker just ends
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def pool(payloads: Sequence[dict[str, Any]], jobs: int | None = None) -> Iterator[dict[str, Any]]:
    """Run the points on a :class:`concurrent.futures.ProcessPoolExecutor`.

    ``jobs`` defaults to every core (``os.cpu_count()``).
    """
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ex = ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1, initializer=_worker_init)
    futures = [ex.submit(run_point, p) for p in payloads]
    clean = False
    try:
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except BrokenProcessPool:
                raise EngineError("a pool worker died (killed or out of memory); "
                                  "run the same command again to resume") from None
        clean = True
    finally:
        if clean:
            ex.shutdown(wait=True)
        else:
            for f in futures:
                f.cancel()
            # the executor has no public way to stop running tasks: end its worker processes
            for proc in list(getattr(ex, "_processes", {}).values()):
                if proc.is_alive():
                    proc.terminate()
            ex.shutdown(wait=True, cancel_futures=True)


def dask(payloads: Sequence[dict[str, Any]], scheduler: str) -> Iterator[dict[str, Any]]:
    """Run the points on the Dask cluster whose scheduler listens at ``scheduler``.

    The workers need ``hpa_core`` and ``hpa_sweep`` importable (the same environment); the
    points travel as parameter trees, so no configuration files are needed there. Dask
    reruns the tasks of a lost worker on the others.
    """
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - pinned in requirements.txt
        raise EngineError(f"--scheduler needs dask.distributed: {exc}") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise EngineError(f"cannot reach the Dask scheduler {scheduler}: "
                          f"{type(exc).__name__}: {exc}") from None
    futures = client.map(run_point, list(payloads), key=[f"hpa-point-{p['id']}" for p in payloads],
                         pure=False)
    try:
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.cancel(futures)
        client.close()
