"""Which results database: `--no-db` (none), `--db PATH` or `--db URL`, the matrix's `db = "..."`,
else a SQLite file under the user's data folder.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

DEFAULT_NAME = "results.sqlite"


def data_folder() -> Path:
    """$XDG_DATA_HOME/maneuver, else ~/.local/share/maneuver (the XDG base directory rule: a
    relative $XDG_DATA_HOME is ignored)."""
    xdg = os.environ.get("XDG_DATA_HOME", "")
    root = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".local" / "share"
    return root / "maneuver"


def default_db() -> Path:
    return data_folder() / DEFAULT_NAME


@dataclass(frozen=True)
class Target:
    """A database to open: its SQLAlchemy URL, and how messages name it (never with a password)."""

    url: str
    display: str
    path: Path | None = None  # a SQLite file


def is_url(text: str) -> bool:
    return "://" in text


def target(text: str | Path, base: Path | None = None) -> Target:
    """A path (relative to `base`, else the current folder) is a SQLite file; a URL is given to
    SQLAlchemy, with plain postgresql:// meaning the psycopg driver (the `postgres` extra)."""
    text = str(text)
    if not is_url(text):
        p = Path(text).expanduser()
        if not p.is_absolute():
            p = (base or Path.cwd()) / p
        p = Path(os.path.abspath(p))
        return Target(f"sqlite:///{p}", str(p), p)
    from sqlalchemy.engine import make_url

    shown = make_url(text).render_as_string(hide_password=True)
    scheme, rest = text.split("://", 1)
    if scheme in ("postgresql", "postgres"):
        text = f"postgresql+psycopg://{rest}"
    path = Path(make_url(text).database or "") if text.startswith("sqlite") and make_url(text).database else None
    return Target(text, shown, path)


def choose(no_db: bool, given: str | None, matrix_db: str | None = None,
           matrix_dir: Path | None = None) -> Target | None:
    """The database a `run` or a `regress` records into; None with --no-db."""
    if no_db:
        return None
    if given:
        return target(given)
    if matrix_db:
        return target(matrix_db, matrix_dir)
    return target(default_db())
