"""Whether the files of a bag are still where its writer put them.

Writing to a file whose folder was deleted (or replaced by another folder of the same
name) succeeds on Linux: the data goes to an unlinked inode and is lost at close, and
nothing fails by itself. :class:`BagFiles` remembers the device and inode of the bag folder
and of every file when it is opened, and tells which files are gone (one ``stat`` each).
"""

from __future__ import annotations

import os
from pathlib import Path

from .mcap_file import FileStats

__all__ = ["BagFiles"]


class BagFiles:
    """The identity (device, inode) of a bag folder and of its files.

    Parameters
    ----------
    path : Path
        The bag folder (it exists).

    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        st = self.path.stat()
        self._dir = (st.st_dev, st.st_ino)
        self._files: list[tuple[str, tuple[int, int], FileStats]] = []

    def add(self, rel: str, fileno: int, stats: FileStats) -> None:
        """Remember a file just opened in the folder (its open descriptor, its counts)."""
        st = os.fstat(fileno)
        self._files.append((rel, (st.st_dev, st.st_ino), stats))

    def folder_is_ours(self) -> bool:
        """Whether ``path`` is still the folder the bag was created in."""
        try:
            st = self.path.stat()
        except OSError:
            return False
        return (st.st_dev, st.st_ino) == self._dir

    def gone(self) -> list[str]:
        """Files (relative paths) no longer at their path, or another file there now."""
        out = []
        for rel, ident, _ in self._files:
            try:
                st = os.stat(self.path / rel)
            except OSError:
                out.append(rel)
                continue
            if (st.st_dev, st.st_ino) != ident:
                out.append(rel)
        return out

    def lost_counts(self, gone: list[str]) -> dict[str, int]:
        """Messages per topic written to the files ``gone``."""
        names = set(gone)
        out: dict[str, int] = {}
        for rel, _, stats in self._files:
            if rel in names:
                for topic, n in stats.channel_counts.items():
                    out[topic] = out.get(topic, 0) + n
        return out
