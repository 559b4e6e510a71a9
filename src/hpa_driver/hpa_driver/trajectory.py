"""``plant.trajectory_csv`` for the driver: the plant's debug dump, rebuilt from ground truth.

The file has, for period k, the true state at t_k and the command held over [t_k, t_k+1]
(the simulator's debug dump). The node cannot look inside its rig; an adapter with ground truth
(:meth:`hpa_driver.adapter.Adapter.truth_row`) gives, with sample k, the true state at t_k
and the command applied over the period that *ended* at t_k. :class:`TruthTrajectory` joins
row k's state with row k+1's applied command, so the file has the plant's columns and
values (``docs/interfaces.md``: ``k, t, <STATE_NAMES>, Q_theta_cmd, Q_x_cmd``, every value as
Python ``repr``; a last row k = N with the final state and empty commands).
"""

from __future__ import annotations

from collections.abc import Sequence

from hpa_core.plant import STATE_NAMES

__all__ = ["TruthTrajectory"]

APPLIED = ("Q_theta_applied", "Q_x_applied")


class TruthTrajectory:
    """Writes the trajectory CSV from ground-truth rows (see the module docstring).

    Parameters
    ----------
    path : str
        The CSV file (created).
    dt : float
        Control period [s] (the ``t`` column is ``k dt``).

    """

    def __init__(self, path: str, dt: float):
        self.dt = dt
        self.f = open(path, "w", buffering=1 << 16)  # noqa: SIM115 - closed in close()
        self.f.write(",".join(("k", "t", *STATE_NAMES, "Q_theta_cmd", "Q_x_cmd")) + "\n")
        self.pending: tuple[int, list[float]] | None = None

    def sample(self, k: int, names: Sequence[str], values: Sequence[float]) -> None:
        """Ground truth of sample ``k``: completes row k − 1, holds row k."""
        d = dict(zip(names, values, strict=True))
        if self.pending is not None and self.pending[0] == k - 1:
            self._row(*self.pending, (d[APPLIED[0]], d[APPLIED[1]]))
        self.pending = (k, [d[n] for n in STATE_NAMES])

    def end(self, k: int, names: Sequence[str], values: Sequence[float]) -> None:
        """The final state at sample ``k`` = N: the last period's row, then the final row."""
        self.sample(k, names, values)
        assert self.pending is not None
        self.f.write(",".join(map(repr, (k, k * self.dt, *self.pending[1]))) + ",,\n")
        self.pending = None
        self.f.flush()

    def _row(self, k: int, state: list[float], Q: tuple[float, float]) -> None:
        self.f.write(",".join(map(repr, (k, k * self.dt, *state, *Q))) + "\n")

    def flush(self) -> None:
        """Flush the file."""
        self.f.flush()

    def close(self) -> None:
        """Close the file."""
        self.f.close()
