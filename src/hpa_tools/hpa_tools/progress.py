"""Progress bars of the command-line tools (tqdm), on stderr, quiet unless a person watches.

Every tool calls :func:`progress_bar`: it is shown when stderr is a terminal (or when forced),
never with ``--json``, and its output never mixes with what a tool prints on stdout.
"""

from __future__ import annotations

import sys
from typing import IO, Any

from tqdm import tqdm

__all__ = ["progress_bar"]


def progress_bar(total: int | None, desc: str, *, unit: str = "it", enabled: bool | None = None,
                 stream: IO[str] | None = None, **kwargs: Any) -> tqdm:
    """A tqdm bar on ``stream`` (stderr by default).

    Parameters
    ----------
    total : int or None
        Steps expected; None for a counter without an end (e.g. messages recorded).
    desc : str
        Label, e.g. ``"hpa-sim amplify_sine"``.
    unit : str
        Name of one step (``"sample"``, ``"msg"``).
    enabled : bool or None
        True: always shown; False: never (``--json``); None: shown when ``stream`` is a
        terminal.
    stream : file, optional
        Where to draw (default ``sys.stderr``).
    **kwargs
        Passed to :class:`tqdm.tqdm` (``unit_scale``, ``mininterval``, ...).

    Returns
    -------
    tqdm.tqdm
        Use ``update``/``n``/``close`` (a disabled bar accepts them and prints nothing).

    """
    stream = sys.stderr if stream is None else stream
    if enabled is None:
        enabled = bool(getattr(stream, "isatty", lambda: False)())
    return tqdm(total=total, desc=desc, unit=unit, file=stream, disable=not enabled,
                dynamic_ncols=True, leave=True, **kwargs)
