"""Shared command-line helpers: stop signals, ROS argument splitting, discovery scope."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterable, MutableMapping, Sequence


def default_discovery_range(environ: MutableMapping[str, str] | None = None) -> str:
    """Set localhost-only discovery unless the user chose a range; return the one in effect.

    The user's choice is ``ROS_AUTOMATIC_DISCOVERY_RANGE`` or ``ROS_LOCALHOST_ONLY``
    (docs/security.md).
    """
    env = os.environ if environ is None else environ
    if "ROS_AUTOMATIC_DISCOVERY_RANGE" not in env and "ROS_LOCALHOST_ONLY" not in env:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST (ROS_LOCALHOST_ONLY)")


class _StopFlag:
    def __init__(self) -> None:
        self.stop = False
        self.signal: int | None = None

    def __call__(self, signum: int, _frame: object) -> None:
        self.stop = True
        self.signal = signum


def one_line(exc: BaseException) -> str:
    """An exception's message on one line (an OSError with its file name)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        text = f"{where}{exc.strerror}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def install_stop_handlers(signals: Iterable[int] = (signal.SIGINT, signal.SIGTERM)) -> _StopFlag:
    """Install handlers that only set a flag (callers end their spin loop on it).

    Parameters
    ----------
    signals : iterable of int
        Signals to catch.

    Returns
    -------
    object
        Flag object with ``stop`` (bool) and ``signal`` attributes.

    """
    flag = _StopFlag()
    for sig in signals:
        signal.signal(sig, flag)
    return flag


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """Separate a command line into the tool's own arguments and ROS arguments.

    ROS arguments are those between ``--ros-args`` and ``--`` (or the end). Unlike
    ``rclpy.utilities.remove_ros_args``, bare ``from:=to`` words outside ``--ros-args`` stay
    the tool's own (``hpa-play --remap a:=b``).

    Parameters
    ----------
    argv : sequence of str
        Arguments without the program name.

    Returns
    -------
    tuple of list
        ``(own, ros)``; ``ros`` starts with ``--ros-args`` when not empty.

    """
    own: list[str] = []
    ros: list[str] = []
    inside = False
    for arg in argv:
        if arg == "--ros-args":
            inside = True
            ros.append(arg)
        elif inside and arg == "--":
            inside = False
        elif inside:
            ros.append(arg)
        else:
            own.append(arg)
    return own, ros


def bad_numbers(args: object, rules: Iterable[tuple[str, str, float, bool]]) -> str | None:
    """The first option whose value is out of range, as one line; None when all are fine.

    The rule of every hpa tool for durations, rates and sizes on its command line: a NaN,
    an infinity or a value below the bound is refused with one line and exit 2 (never a
    traceback, never a silently absurd run).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments (an option left at None is not checked).
    rules : iterable of (option, attribute, lowest, open)
        ``--flush-interval``, its attribute name, the lowest value, and whether the lowest
        value itself is refused (``open``: ``> lowest``, else ``>= lowest``).

    Returns
    -------
    str or None
        ``"--delay -1: expected a value >= 0"`` style message.

    """
    import math

    for option, attr, lowest, is_open in rules:
        value = getattr(args, attr, None)
        if value is None:
            continue
        ok = math.isfinite(value) and (value > lowest if is_open else value >= lowest)
        if not ok:
            return f"{option} {value:g}: expected a value {'>' if is_open else '>='} {lowest:g}"
    return None
