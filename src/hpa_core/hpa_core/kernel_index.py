"""The indices of a compiled kernel's packed arrays, generated from the arrays' name lists.

A kernel (``controller_kernel``, ``plant_kernel``) packs its constants and its state into flat
float arrays; the order is one tuple of names per array, and that tuple is the only place the
layout is written. :func:`layout` turns it into an :class:`enum.IntEnum` (member ``NAME`` = the
name upper-cased, value = its position), which the kernels index with (``C[CP.RHO]``) and numba
compiles as constants: no index is numbered by hand, and a name appears once.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

__all__ = ["layout"]


def layout(name: str, names: Sequence[str]) -> type[IntEnum]:
    """The indices of a packed array whose entries are ``names``, in that order.

    Parameters
    ----------
    name : str
        The enum's name (for its repr).
    names : sequence of str
        The entries, unique once upper-cased.

    Returns
    -------
    type of IntEnum
        Member ``n.upper()`` = the index of ``n``.

    Raises
    ------
    ValueError
        Two names that are the same upper-cased.

    """
    members = [n.upper() for n in names]
    if len(set(members)) != len(members):
        raise ValueError(f"{name}: repeated names in the layout")
    return IntEnum(name, [(m, i) for i, m in enumerate(members)])
