"""One background thread that runs a bag writer's jobs in submission order.

Finishing a split file (its final ``rosbag2`` record, indexes, summary) and serializing
checkpoints run here, off the receive path; the caller learns of a failed job at its next
split (:meth:`SerialJobs.raise_failed`) or when it waits (:meth:`SerialJobs.wait`).
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

__all__ = ["SerialJobs"]


class SerialJobs:
    """Jobs run one after the other on one thread.

    Parameters
    ----------
    name : str
        Thread name prefix.

    """

    def __init__(self, name: str) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=name)
        self._jobs: list[Future] = []

    def submit(self, fn: Any, *args: Any) -> None:
        """Queue ``fn(*args)`` (finished jobs are forgotten, failed ones kept to report)."""
        self._jobs = [j for j in self._jobs if not j.done() or j.exception() is not None]
        self._jobs.append(self._pool.submit(fn, *args))

    def raise_failed(self, error: type[Exception], what: str) -> None:
        """Raise ``error(f"{what}: {exc}")`` for the first finished job that failed."""
        for job in self._jobs:
            if job.done() and job.exception() is not None:
                exc = job.exception()
                self._jobs.remove(job)
                raise error(f"{what}: {exc}") from exc

    def wait(self) -> None:
        """Wait for every queued job; re-raise the first failure."""
        for job in list(self._jobs):
            job.result()
        self._jobs.clear()

    def wait_quietly(self) -> None:
        """Wait for every queued job, ignoring failures (the bag is abandoned)."""
        for job in list(self._jobs):
            try:
                job.result()
            except Exception:  # noqa: BLE001,S110 - the bag is abandoned anyway
                pass
        self._jobs.clear()

    def shutdown(self) -> None:
        """Wait for the queued jobs and end the thread."""
        self._pool.shutdown(wait=True)
