"""Files as the checker looks for them."""

from __future__ import annotations

from pathlib import Path


def is_file(path: str | Path) -> bool:
    """Path.is_file, but False (not an OSError) for a name the OS refuses, e.g. one too long."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False
