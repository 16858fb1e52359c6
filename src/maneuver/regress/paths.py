"""The files a matrix (or the command line) names for a batch: paths and glob patterns, each looked at
only inside the allowed folders when a matrix names it (docs/security.md): a pattern is listed only
there, a plain name tested only there, and no error names or tells the existence of a file outside.
"""

from __future__ import annotations

import glob
from pathlib import Path
from typing import Callable

from maneuver.errors import ConfigFileError
from maneuver.plan.files import OutsideRoots, Roots, gate, not_a_file, resolved


def named_files(patterns: list[str], base: Path, what: str, roots: Roots | None = None,
                where: Callable[..., ConfigFileError] | None = None, suffix: str = "",
                error: type[Exception] = ValueError) -> list[str]:
    """The files the patterns name, absolute; with `roots` (a matrix's), each inside them and of
    its kind (`suffix`). A pattern that names none, or a file it may not name, is an error at its
    place in the matrix (`where(message, pattern)`), or an `error` (the batch's) for sequences given
    on the command line."""
    out: list[str] = []
    for p in patterns:
        full = p if Path(p).is_absolute() else str(base / p)
        # absolute: a Dask worker or a rerun may start in another folder
        magic = glob.has_magic(full)

        def fail(message: str, p: str = p) -> Exception:
            return where(message, p) if where is not None else error(message)

        if roots is not None:  # nothing outside is looked at: not listed, not tested for existence
            _may_look(full, p, roots, what, fail, magic)
        hits = [str(resolved(h)) for h in (sorted(glob.glob(full)) if magic else
                                           ([full] if not_a_file(full) != "not found" else []))]
        if magic and roots is not None:  # a link inside leading out: as if nothing matched there
            hits = [h for h in hits if roots.holds(Path(h))]
        if not hits:
            raise fail(f"no {what} matches '{p}'" + (f" (in {base})" if not Path(p).is_absolute() else ""))
        for h in hits if roots is not None else ():
            if not h.endswith(suffix):  # any other file would be read as one, and its lines quoted
                raise fail(f"{what} '{h}' does not end in {suffix}")
        out += [h for h in hits if h not in out]
    return out


def _may_look(full: str, p: str, roots: Roots, what: str, fail: Callable[[str], Exception], magic: bool) -> None:
    """Before a matrix's name is looked at: a pattern lists only inside the allowed folders, a plain
    name (its links followed) lies in them; else an error naming what the matrix wrote, nothing more."""
    if magic:
        _glob_stays_inside(full, p, roots, what, fail)
        return
    try:
        gate(full, Path(), roots, what)
    except OutsideRoots as e:
        raise fail(str(e).replace(f"'{full}'", f"'{p}'", 1)) from None


def _glob_stays_inside(full: str, p: str, roots: Roots, what: str, err: Callable[[str], Exception]) -> None:
    """A matrix's pattern is listed only inside the allowed folders: its folder before the first
    wildcard lies in them, and it does not go up ('..') after one. Else an error naming the pattern
    alone, before any folder outside is read (so nothing outside is listed, named or told to exist)."""
    parts = Path(full).parts
    k = next(i for i, x in enumerate(parts) if glob.has_magic(x))
    if ".." in parts[k:]:
        raise err(f"{what} pattern '{p}' goes up ('..') after a wildcard: name the folder before the wildcard")
    if not roots.holds(resolved(Path(*parts[:k]))):
        raise err(f"{what} pattern '{p}' lists a folder outside the allowed folders: {roots.rule}")
