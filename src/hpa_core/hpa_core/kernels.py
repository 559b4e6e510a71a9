"""Which implementation of the compiled core runs: the numba kernels or the readable reference.

The plant (:mod:`hpa_core.plant_kernel`), the passive controller's step and the storage
function W (:mod:`hpa_core.controller_kernel`) each exist twice: a readable Python
implementation, the reference a reader checks against the paper, and a compiled port of it,
operation for operation, that agrees with the reference to round-off (tested on every
shipped scenario). ``compiled`` runs the port, ``python`` the reference.

One switch for all of them: the environment variable ``HPA_KERNEL`` (``compiled``, the
default, or ``python``); an explicit ``kernel=`` argument wins. ``HPA_PLANT_KERNEL``, the
plant's former switch, still selects the plant's kernel alone.
"""

from __future__ import annotations

import os

__all__ = ["KERNELS", "ENV", "choose", "warm_up"]

KERNELS = ("compiled", "python")
ENV = "HPA_KERNEL"


def choose(kernel: str | None = None, what: str = "kernel", legacy_env: str | None = None) -> str:
    """The kernel to use: ``kernel`` if given, else ``$legacy_env``, else ``$HPA_KERNEL``.

    Parameters
    ----------
    kernel : {"compiled", "python"} or None
        An explicit choice.
    what : str
        What is chosen, for the error message (``"plant kernel"``).
    legacy_env : str, optional
        A former, more specific environment variable that still wins over ``HPA_KERNEL``.

    Raises
    ------
    ValueError
        For a name other than ``compiled`` or ``python`` (naming where it came from).

    """
    source = "argument"
    if not kernel and legacy_env and os.environ.get(legacy_env):
        kernel, source = os.environ[legacy_env], legacy_env
    if not kernel:
        kernel, source = os.environ.get(ENV) or "compiled", ENV
    if kernel not in KERNELS:
        raise ValueError(f"{what} {kernel!r} (from the {source}): expected one of {KERNELS}")
    return kernel


def warm_up() -> None:
    """Load (or compile) the compiled kernels now, unless ``HPA_KERNEL`` selects the references.

    The plant and the controller do this when they are built; a tool that times a run calls it
    first so that the one-off load (≈ 15 ms each from the cache) stays out of the figure.
    """
    if choose() == "compiled":
        from . import controller_kernel, plant_kernel

        plant_kernel.warm_up()
        controller_kernel.warm_up()
