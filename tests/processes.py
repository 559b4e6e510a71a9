"""Child processes for the integration tests (tests/nodes and tests/bag share this).

A :class:`Proc` collects its stdout lines on a thread and writes stderr to ``<log_dir>/<name>.err``;
a :class:`Launcher` starts them and kills whatever is left at teardown.
"""

from __future__ import annotations

import json
import queue
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Any


class Proc:
    """A child process whose stdout lines are collected by a thread.

    Parameters
    ----------
    name : str
        Label for messages and the stderr file name.
    cmd : list of str
        Command line.
    env : dict
        Environment (the test's DDS domain etc.).
    log_dir : Path
        Where ``<name>.err`` is written.
    ignore_sigint : bool
        Start the child with SIGINT ignored, as ``&`` in a non-interactive shell does.
    cwd : Path, optional
        Working directory.
    """

    def __init__(self, name: str, cmd: list[str], env: dict[str, str], log_dir: Path,
                 ignore_sigint: bool = False, cwd: Path | None = None):
        self.name = name
        self.cmd = cmd
        self.stderr_path = log_dir / f"{name}.err"
        self._err = open(self.stderr_path, "wb")  # noqa: SIM115

        def _pre():  # what '&' in a non-interactive shell does to the child
            signal.signal(signal.SIGINT, signal.SIG_IGN)

        self.popen = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL,
                                      stdout=subprocess.PIPE, stderr=self._err, text=True,
                                      bufsize=1, preexec_fn=_pre if ignore_sigint else None,
                                      cwd=cwd)
        self.lines: list[str] = []
        self._q: queue.Queue[str | None] = queue.Queue()
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))
            self._q.put(self.lines[-1])
        self._q.put(None)

    def wait_line(self, prefix: str, timeout: float = 60.0) -> str:
        """Return the first (new) stdout line starting with ``prefix``."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"{self.name}: no {prefix!r} in {timeout} s; "
                                     f"stdout={self.lines}; stderr={self.stderr()[-3000:]}")
            try:
                line = self._q.get(timeout=min(left, 0.5))
            except queue.Empty:
                continue
            if line is None:
                raise AssertionError(f"{self.name} exited ({self.popen.poll()}) before "
                                     f"{prefix!r}; stdout={self.lines}; "
                                     f"stderr={self.stderr()[-3000:]}")
            if line.startswith(prefix):
                return line

    def send(self, sig: int) -> None:
        """Send a signal if the child still runs."""
        if self.popen.poll() is None:
            self.popen.send_signal(sig)

    def wait(self, timeout: float = 120.0) -> int:
        """Wait for the exit code."""
        rc = self.popen.wait(timeout=timeout)
        self._t.join(timeout=5)
        return rc

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 30.0) -> int:
        """Signal the child and wait for its exit code."""
        self.send(sig)
        return self.wait(timeout)

    def json_line(self) -> dict:
        """The last stdout line that parses as a JSON object."""
        for line in reversed(self.lines):
            if line.startswith("{"):
                return json.loads(line)
        raise AssertionError(f"{self.name}: no JSON line in {self.lines}")

    def stderr(self) -> str:
        """Everything the child wrote to stderr so far."""
        self._err.flush()
        try:
            return self.stderr_path.read_text(errors="replace")
        except OSError:
            return ""

    def kill(self) -> None:
        """SIGKILL if still running; close the stderr file."""
        if self.popen.poll() is None:
            self.popen.kill()
            try:
                self.popen.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        self._err.close()


class Launcher:
    """Starts :class:`Proc` children with the test's environment; :meth:`kill_all` at teardown."""

    def __init__(self, env: dict[str, str], log_dir: Path, cwd: Path | None = None):
        self.env = env
        self.log_dir = log_dir
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.cwd = cwd
        self.started: list[Proc] = []

    def start(self, name: str, cmd: list[str], **kw: Any) -> Proc:
        """Start ``cmd`` as child ``name``."""
        kw.setdefault("cwd", self.cwd)
        p = Proc(name, cmd, self.env, self.log_dir, **kw)
        self.started.append(p)
        return p

    def kill_all(self) -> None:
        """Kill every child still running."""
        for p in self.started:
            p.kill()
