"""The process supervisor: start nodes, wait until they are ready, stop them in order.

One implementation for ``scripts/run_suite.sh`` (:mod:`hpa_procs.suite`), the integration tests
(``tests/processes.py``) and ``hpa-replay-check --mode ros``.

* :class:`Proc` is one child: its stdout lines are collected by a thread (and copied to
  ``<log_dir>/<name>.out`` when asked), its stderr goes to ``<log_dir>/<name>.err``.
* :class:`Supervisor` starts children with one environment, brings lifecycle nodes up with
  the standard lifecycle services (:class:`hpa_procs.lifecycle.LifecycleClient`: configure,
  then activate, then wait for ``active``; readiness is the lifecycle state, not a stdout
  line) and stops them in the reverse order of their start (SIGTERM, then SIGKILL after a
  timeout).
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import IO

from hpa_ros.discovery import DISCOVERY_VARIABLE, PROFILE_VARIABLES

__all__ = ["Proc", "Supervisor", "SupervisorError", "find_exe"]


class SupervisorError(RuntimeError):
    """A child failed to start, to become ready, or died."""


def find_exe(name: str, package: str, module: str | None = None,
             roots: Sequence[Path] = ()) -> list[str]:
    """Command prefix of a console script.

    Looked up next to this Python (the venv), on PATH, in ``<root>/install/<pkg>/lib/<pkg>/``
    and ``$COLCON_PREFIX_PATH/<pkg>/lib/<pkg>/``; else ``python -m module`` when given.

    Raises
    ------
    SupervisorError
        Not found.

    """
    import shutil

    local = Path(sys.executable).parent / name
    if local.exists():
        return [str(local)]
    found = shutil.which(name)
    if found:
        return [found]
    prefixes = [Path(r) / "install" for r in roots]
    prefixes += [Path(p) for p in os.environ.get("COLCON_PREFIX_PATH", "").split(os.pathsep) if p]
    for pre in prefixes:
        cand = pre / package / "lib" / package / name
        if cand.is_file() and os.access(cand, os.X_OK):
            return [str(cand)]
    if module is not None:
        return [sys.executable, "-m", module]
    raise SupervisorError(f"{name} not found")


class Proc:
    """A child process whose stdout lines are collected by a thread.

    Parameters
    ----------
    name : str
        Label for messages and the log file names.
    cmd : list of str
        Command line.
    env : mapping
        Environment.
    log_dir : Path
        Where ``<name>.err`` (and with ``tee`` ``<name>.out``) are written.
    ignore_sigint : bool
        Start the child with SIGINT ignored, as ``&`` in a non-interactive shell does.
    cwd : Path, optional
        Working directory.
    tee : bool
        Also write stdout to ``<log_dir>/<name>.out``.
    new_session : bool
        Own process group, so a terminal's Ctrl-C reaches only the supervisor, which then
        stops the children in order.

    """

    def __init__(self, name: str, cmd: Sequence[str], env: Mapping[str, str], log_dir: Path,
                 ignore_sigint: bool = False, cwd: Path | None = None, tee: bool = False,
                 new_session: bool = False):
        self.name = name
        self.cmd = list(cmd)
        self.stderr_path = log_dir / f"{name}.err"
        self._err = open(self.stderr_path, "wb")  # noqa: SIM115 - closed in kill()/wait()
        self._out: IO[str] | None = (open(log_dir / f"{name}.out", "w")  # noqa: SIM115
                                     if tee else None)

        def _pre():  # what '&' in a non-interactive shell does to the child
            signal.signal(signal.SIGINT, signal.SIG_IGN)

        self.popen = subprocess.Popen(self.cmd, env=dict(env), stdin=subprocess.DEVNULL,
                                      stdout=subprocess.PIPE, stderr=self._err, text=True,
                                      bufsize=1, preexec_fn=_pre if ignore_sigint else None,
                                      cwd=cwd, start_new_session=new_session)
        self.pid = self.popen.pid
        self.lines: list[str] = []
        self._q: queue.Queue[str | None] = queue.Queue()
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))
            if self._out is not None:
                self._out.write(line)
                self._out.flush()
            self._q.put(self.lines[-1])
        self._q.put(None)

    def alive(self) -> bool:
        """Whether the child still runs."""
        return self.popen.poll() is None

    def has_line(self, prefix: str) -> bool:
        """Whether a stdout line so far starts with ``prefix``."""
        return any(line.startswith(prefix) for line in self.lines)

    def wait_line(self, prefix: str, timeout: float = 60.0) -> str:
        """Return the first (new) stdout line starting with ``prefix``.

        Raises
        ------
        AssertionError
            Not within ``timeout`` or the child exited first (the message has its output).

        """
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

    def wait(self, timeout: float | None = 120.0) -> int:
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

    def stderr_tail(self, n: int = 2000) -> str:
        """The last ``n`` characters of stderr."""
        return self.stderr()[-n:]

    def kill(self) -> None:
        """SIGKILL if still running; close the log files."""
        if self.popen.poll() is None:
            self.popen.kill()
            try:
                self.popen.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        self._t.join(timeout=2)
        self._err.close()
        if self._out is not None:
            self._out.close()


class Supervisor:
    """Starts children with one environment; readiness by lifecycle state; ordered stop.

    Parameters
    ----------
    env : mapping
        Environment of every child (its ``ROS_DOMAIN_ID`` is the lifecycle client's too).
    log_dir : Path
        Where the children's logs go (created).
    cwd : Path, optional
        Working directory of the children.
    log : callable, optional
        Progress messages (``log("started plant (pid 123)")``).
    cancel : callable, optional
        ``cancel() -> bool``: a signal asked to stop; every wait then ends with
        :class:`SupervisorError` ``interrupted`` (signal handlers only set a flag).

    """

    def __init__(self, env: Mapping[str, str], log_dir: Path, cwd: Path | None = None,
                 log: Callable[[str], None] | None = None,
                 cancel: Callable[[], bool] | None = None):
        self.env = dict(env)
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.cwd = cwd
        self.log = log or (lambda _m: None)
        self.started: list[Proc] = []
        self.cancel = cancel
        self._lifecycle = None

    def interrupted(self) -> bool:
        """Whether :attr:`cancel` asks to stop."""
        return self.cancel is not None and self.cancel()

    def wait_exit(self, proc: Proc) -> int:
        """Wait for a child's exit code (or :class:`SupervisorError` when interrupted)."""
        while True:
            try:
                return proc.wait(timeout=0.1)
            except subprocess.TimeoutExpired:
                if self.interrupted():
                    raise SupervisorError("interrupted") from None

    def wait_line(self, proc: Proc, prefix: str, timeout: float = 60.0) -> str:
        """A child's stdout line starting with ``prefix`` (interruptible)."""
        deadline = time.monotonic() + timeout
        while True:
            if self.interrupted():
                raise SupervisorError("interrupted")
            for line in proc.lines:
                if line.startswith(prefix):
                    return line
            if not proc.alive():
                raise SupervisorError(f"{proc.name} exited ({proc.popen.poll()}) before "
                                      f"{prefix!r}:\n{proc.stderr_tail()}")
            if time.monotonic() > deadline:
                raise SupervisorError(f"{proc.name}: no {prefix!r} after {timeout:g} s:\n"
                                      f"{proc.stderr_tail()}")
            time.sleep(0.05)

    # ------------------------------------------------------------------ start ----------
    def start(self, name: str, cmd: Sequence[str], **kw: object) -> Proc:
        """Start ``cmd`` as child ``name`` (keyword arguments go to :class:`Proc`)."""
        kw.setdefault("cwd", self.cwd)
        p = Proc(name, cmd, self.env, self.log_dir, **kw)  # type: ignore[arg-type]
        self.started.append(p)
        self.log(f"started {name} (pid {p.pid})")
        return p

    @property
    def lifecycle(self):
        """The :class:`hpa_procs.lifecycle.LifecycleClient` on the children's domain."""
        if self._lifecycle is None:
            from .lifecycle import LifecycleClient

            dom = self.env.get("ROS_DOMAIN_ID")
            # the client applies the discovery range (and the loopback profile) to this
            # process's environment before rclpy.init: the children's range, then every
            # variable it touches put back, or the next launcher's children inherit a stale
            # profile path as "the user's own" and bind every interface
            touched = (DISCOVERY_VARIABLE, "ROS_LOCALHOST_ONLY", *PROFILE_VARIABLES)
            old = {v: os.environ.get(v) for v in touched}
            if DISCOVERY_VARIABLE in self.env:
                os.environ[DISCOVERY_VARIABLE] = self.env[DISCOVERY_VARIABLE]
            try:
                self._lifecycle = LifecycleClient(int(dom) if dom else None)
                self._lifecycle.cancel = self.cancel
            finally:
                for v, val in old.items():
                    if val is None:
                        os.environ.pop(v, None)
                    else:
                        os.environ[v] = val
        return self._lifecycle

    def bring_up(self, proc: Proc, node: str, timeout: float = 60.0,
                 before_activate: Callable[[], None] | None = None) -> None:
        """Configure and activate a node started with ``-p autostart:=false``; wait for active.

        ``before_activate`` runs between configure and activate (e.g. to let a recorder store
        the configured node's parameters before its run starts).

        Raises
        ------
        SupervisorError
            The process died, or configure/activate failed (its stderr tail is in the message).

        """
        from .lifecycle import LifecycleError

        lc = self.lifecycle
        try:
            lc.wait_for(node, "unconfigured", timeout, alive=proc.alive)
            lc.change(node, "configure", timeout)
            if before_activate is not None:
                before_activate()
            lc.change(node, "activate", timeout)
            lc.wait_for(node, "active", timeout, alive=proc.alive)
        except LifecycleError as exc:
            if self.interrupted():
                raise SupervisorError("interrupted") from None
            time.sleep(0.2)
            raise SupervisorError(f"{exc}\n{proc.stderr_tail()}") from exc

    def wait_active(self, proc: Proc, node: str, timeout: float = 60.0) -> None:
        """Wait until a node (autostart) reports ``active`` through get_state."""
        from .lifecycle import LifecycleError

        try:
            self.lifecycle.wait_for(node, "active", timeout, alive=proc.alive)
        except LifecycleError as exc:
            if self.interrupted():
                raise SupervisorError("interrupted") from None
            raise SupervisorError(f"{exc}\n{proc.stderr_tail()}") from exc

    # ------------------------------------------------------------------ stop -----------
    def stop_all(self, timeout: float = 15.0) -> dict[str, int | None]:
        """SIGTERM every child in the reverse order of start; SIGKILL after ``timeout``.

        Returns
        -------
        dict
            Name → exit code.

        """
        codes: dict[str, int | None] = {}
        for p in reversed(self.started):
            if p.alive():
                p.send(signal.SIGTERM)
                try:
                    p.wait(timeout)
                except subprocess.TimeoutExpired:
                    self.log(f"{p.name} did not stop, killing it")
            p.kill()
            codes[p.name] = p.popen.returncode
        self.close()
        return codes

    def kill_all(self) -> None:
        """Kill every child still running (test teardown)."""
        for p in self.started:
            p.kill()
        self.close()

    def close(self) -> None:
        """Release the lifecycle client."""
        if self._lifecycle is not None:
            self._lifecycle.close()
            self._lifecycle = None
