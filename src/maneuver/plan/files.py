"""Files as the checker looks for them, and the one gate every file a sequence (or a matrix) names
goes through (docs/security.md).

A sequence is untrusted input: it may read a file only inside the allowed roots, which are
- its project folder: the sequence's folder and its parents up to the first that holds a marker,
  the lab's `regress.toml` or a `.maneuver` file (without a marker: the sequence's folder alone);
- the shipped data: the package's benches and cycles, and the repository's vehicles/;
- the folders the operator names with `--allow-path` (or `allow_paths` in the lab's config).
Paths are resolved (symlinks followed, `..` folded) before the test, so neither `../` nor a
symlink leads out.
"""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass
from pathlib import Path

import maneuver
from maneuver.errors import ManeuverError
from maneuver.limits import not_regular

MARKERS = ("regress.toml", ".maneuver")  # a folder holding one of these is a project's top
PACKAGE = Path(maneuver.__file__).resolve().parent
SHIPPED = tuple(p for p in (PACKAGE / "benches", PACKAGE / "cycles", PACKAGE.parent.parent / "vehicles") if p.is_dir())
RULE = ("a sequence reads files only inside its project folder (its folder and the parents up to one holding "
        "regress.toml or .maneuver), the shipped data, and the folders given with --allow-path")


class OutsideRoots(ManeuverError, ValueError):
    """A named file resolves outside the allowed roots; the message names the file and the rule."""


def is_file(path: str | Path) -> bool:
    """Path.is_file, but False (not an OSError) for a name the OS refuses, e.g. one too long."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def not_a_file(path: str | Path) -> str | None:
    """None for a regular file; else what it is instead, for the message: 'not found', a folder, or
    a FIFO, a socket or a device (which a reader must not open: a FIFO would block it)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return "not found"
    return not_regular(mode)


def wrong_kind(what: str, path: str | Path, problem: str) -> str:
    """The message for a named file that is there but no regular file (not_a_file's `problem`)."""
    return f"{what} {shown(path)} is {problem}: only a regular file is read"


def resolved(path: str | Path) -> Path:
    """The path with its links followed and `..` folded; as it stands, made absolute, where the OS
    refuses (a link loop, a name too long)."""
    try:
        return Path(path).resolve()
    except (OSError, RuntimeError, ValueError):  # a symlink loop, a name the OS refuses
        return Path(path).absolute()


def project_root(path: str | Path) -> Path:
    """The project folder of a sequence (or matrix) file: its folder, or the nearest parent holding
    a marker (regress.toml, .maneuver)."""
    folder = resolved(path).parent
    for candidate in (folder, *folder.parents):
        if any(is_file(candidate / marker) for marker in MARKERS):
            return candidate
    return folder


BENCH_RULE = ("a sequence names a bench of the lab's: a shipped one, or one in the lab's benches folder "
              "(--benches DIR, or benches in the lab's config); the bench and its limits are the lab's")


@dataclass(frozen=True)
class Roots:
    """Folders the files may lie in, and the rule that says so (for the message)."""

    folders: tuple[Path, ...]
    rule: str = RULE

    @classmethod
    def of(cls, source: str | Path, allow: tuple[str | Path, ...] = ()) -> "Roots":
        """What the sequence (or matrix) file `source` may read: its project folder, the shipped
        data and the operator's `allow` folders."""
        return cls((project_root(source), *SHIPPED, *(resolved(a) for a in allow)))

    @classmethod
    def benches(cls, lab_folders: tuple[str | Path, ...] = ()) -> "Roots":
        """Where a bench file a sequence (or matrix) names may lie: the shipped benches, the lab's."""
        return cls((PACKAGE / "benches", *(resolved(f) for f in lab_folders)), BENCH_RULE)

    def holds(self, path: Path) -> bool:
        return any(path == root or path.is_relative_to(root) for root in self.folders)


def owns_real_bench(lab, ref: str, path: str | Path) -> bool:
    """Whether a real bench that a sequence or a batch names is the lab's (`lab`: params.lab.Lab):
    listed in real_benches (by its name or its file's), or a file in the lab's benches folders (links
    followed). Only then is it used without the command line naming it (docs/security.md)."""
    if ref in lab.real_benches or Path(path).stem in lab.real_benches:
        return True
    return Roots(Roots.benches(lab.benches).folders[1:]).holds(resolved(path))


def gate(name: str | Path, base: Path, roots: Roots, what: str) -> Path:
    """THE gate for a file a sequence or a matrix names: `name` relative to `base` (the naming
    file's folder) or absolute, is resolved (symlinks too) and tested; -> `base / name`, as the
    messages and records show it, if it lies inside `roots`; else OutsideRoots with a message naming the file and the rule. It does not test that
    the file exists (the caller says 'not found' in its own words).

    Every reader of a named file calls this first, with the Roots of the file that names it
    (Roots.of(that_file, lab.allow)): the checker (plan/header.py, and Context.input_file, which
    also reports at the name's span; Context.roots are the sequence's roots), the matrix
    (regress/batch.py) and `use "file.mnv"` (a used file's own names then go through Roots.of the
    sequence that uses it: one project, one set of roots).
    """
    joined = base / name
    path = resolved(joined)
    if not roots.holds(path):
        raise OutsideRoots(f"{what} '{name}' is outside the allowed folders: {roots.rule}")
    return joined


def shown(path: str | Path) -> str:
    """A path as an error shows it: normalised ('a/../b' -> 'b'), as the user named it otherwise."""
    return os.path.normpath(str(path))


def nearest(path: str | Path, n: int = 3) -> list[str]:
    """The names beside a missing file closest to it (in the nearest folder that exists), for a
    did-you-mean."""
    p = Path(shown(path))
    if resolved(p) != resolved(path):  # a link before a '..': the folder the text shows is not the real one
        return []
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
