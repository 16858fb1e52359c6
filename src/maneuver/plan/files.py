"""Files as the checker looks for them."""

from __future__ import annotations

import difflib
import os
from pathlib import Path


def is_file(path: str | Path) -> bool:
    """Path.is_file, but False (not an OSError) for a name the OS refuses, e.g. one too long."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def shown(path: str | Path) -> str:
    """A path as an error shows it: normalised ('a/../b' -> 'b'), as the user named it otherwise."""
    return os.path.normpath(str(path))


def nearest(path: str | Path, n: int = 3) -> list[str]:
    """The names beside a missing file closest to it (in the nearest folder that exists), for a
    did-you-mean."""
    p = Path(shown(path))
    folder, wanted = p.parent, p.name
    try:
        while not folder.is_dir() and folder != folder.parent:
            wanted, folder = folder.name, folder.parent
        names = sorted(e.name + ("/" if e.is_dir() else "") for e in folder.iterdir())
    except (OSError, ValueError):
        return []
    close = difflib.get_close_matches(wanted, names, n=n, cutoff=0.7)
    return [str(folder / c) if str(folder) != "." else c for c in close]


def missing_hint(path: str | Path, base_hint: str) -> str:
    close = nearest(path)
    return (f"did you mean {' or '.join(repr(c) for c in close)}? " if close else "") + base_hint


def relative(base: str | Path, name: str) -> Path:
    """A file a sequence names (`use "common/warmup.mnv"`), relative to the folder of the file that
    names it unless absolute."""
    p = Path(name)
    return p if p.is_absolute() else Path(base) / p
