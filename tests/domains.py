"""The DDS domain of a test: one picker for every suite.

By default the node and driver tests take domains 1..99 and the other suites 100..200, so
that a process left over by one suite never crosses the next. ``HPA_TEST_DOMAINS=LO-HI``
(e.g. ``41-80``) narrows every suite to that range: parallel worktrees on one machine set
disjoint ranges, or their runs cross.
"""

from __future__ import annotations

import os


def domain_range(default: tuple[int, int]) -> tuple[int, int]:
    """``HPA_TEST_DOMAINS`` as ``(lo, hi)`` (inclusive), else ``default``."""
    spec = os.environ.get("HPA_TEST_DOMAINS", "").strip()
    if not spec:
        return default
    lo, _, hi = spec.partition("-")
    lo_i, hi_i = int(lo), int(hi or lo)
    if not 0 <= lo_i <= hi_i <= 232:
        raise ValueError(f"HPA_TEST_DOMAINS={spec!r}: expected LO-HI within 0..232")
    return lo_i, hi_i


def pick(seed: int, default: tuple[int, int]) -> int:
    """A domain in the range, spread by ``seed``."""
    lo, hi = domain_range(default)
    return lo + seed % (hi - lo + 1)
