"""A run's output folder: made, locked against a second run, cleared of an earlier run's files, and
checked writable before the bench moves (docs/results.md, "The output folder").

The lock is an advisory `flock` on `.maneuver.lock` in the folder: the kernel releases it when the
process ends however it ends, so a killed run never leaves a folder locked.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from maneuver.errors import ManeuverError

LOCK = ".maneuver.lock"
# what a run (and `maneuver report`/`plot` on it) writes: an earlier run's are removed, nothing else
OUTPUTS = ("result.json", "result.json.tmp", "recording.csv", "events.jsonl", "calibration.toml", "report.html",
           "junit.xml", "recording.mf4", "reports.json")
PLOTS = "plot_*.png"


class FolderError(ManeuverError):
    """The output folder cannot be used: the message names it and says why."""


class RunFolder:
    def __init__(self, path: Path):
        self.path = path
        self._lock = None

    def __enter__(self) -> "RunFolder":
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def open(self) -> None:
        """Make the folder, take its lock, and remove an earlier run's files."""
        path = self.path
        if path.exists() and not path.is_dir():
            raise FolderError(f"{path}: not a folder (a file of that name exists); give another --out")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise FolderError(f"{path}: cannot make the output folder: {e.strerror or e}") from None
        self._take_lock()
        for name in OUTPUTS:
            _remove(path / name)
        for stale in path.glob(PLOTS):
            _remove(stale)

    def _take_lock(self) -> None:
        try:
            fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise FolderError(f"{self.path}: cannot write into the output folder: {e.strerror or e}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            os.close(fd)
            raise FolderError(f"{self.path}: another run is writing into this folder"
                              + (f" (process {holder})" if holder.isdigit() else "")
                              + "; wait for it to end, or give another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode("ascii"), 0)
        self._lock = fd

    def close(self) -> None:
        """Remove the lock file and release the lock (safe twice): the folder holds the run's files only."""
        if self._lock is not None:
            (self.path / LOCK).unlink(missing_ok=True)
            os.close(self._lock)
            self._lock = None


def _remove(path: Path) -> None:
    try:
        path.unlink(missing_ok=True)
    except IsADirectoryError:
        raise FolderError(f"{path}: a folder where the run writes a file; remove it or give another --out") from None
    except OSError as e:
        raise FolderError(f"{path}: an earlier run's file cannot be removed: {e.strerror or e}") from None
