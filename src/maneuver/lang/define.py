"""Go to definition: a string that names a file goes to that file (a vehicle, a trace, a
calibration, a file of procedures in `use "common/warmup.mnv"`); a name goes to the line that
defines it (`step NAME`, `procedure NAME(...)`, `param NAME = ...`), in this file or in a file it
uses, followed through its own `use` lines.

Strings and names are found with the grammar's STRING and NAME patterns on the line, so that a file
with an error elsewhere still has its definitions.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

from lsprotocol import types as lsp
from pygls import uris

from maneuver.lang.tokens import pattern
from maneuver.limits import MAX_SEQUENCE_BYTES, Unreadable, read_text
from maneuver.plan.files import Roots, not_a_file

#: the keywords that define a name at the start of a line
DEFINING = ("step", "procedure", "param")
USE = "use"

Reader = Callable[[Path], "str | None"]


def read_disk(path: Path) -> str | None:
    """A library file as on disk, within a sequence's limit; None if it cannot be (a FIFO, too large)."""
    try:
        return read_text(path, MAX_SEQUENCE_BYTES)
    except (OSError, Unreadable):
        return None


def definition(text: str, line: int, character: int, path: Path, read: Reader = read_disk) -> list[lsp.Location]:
    """Where what is at a 0-based line and character (code points) is defined; [] if nowhere."""
    lines = text.split("\n")
    if not 0 <= line < len(lines):
        return []
    here = lines[line]
    for match in pattern("STRING").finditer(here):
        if match.start() <= character < match.end():
            named = (path.parent / match.group()[1:-1]).resolve()
            # only where the checker would read it: the sequence's allowed folders
            return [_location(named, 0, 0, 0)] if _roots(path).holds(named) and not not_a_file(named) else []
    name = _name_at(here, character)
    if name is None:
        return []
    for file, body in _files(text, path, read):
        for n, row in enumerate(body.split("\n")):
            found = _defines().match(row)
            if found and found.group(2) == name:
                return [_location(file, n, found.start(2), found.end(2))]
    return []


def defined(text: str, path: Path, keyword: str, read: Reader = read_disk) -> list[tuple[str, Path, int]]:
    """Every name a `keyword` line defines (`procedure`, `param`) in this file and the files it
    uses: (name, file, 0-based line)."""
    out = []
    for file, body in _files(text, path, read):
        for n, row in enumerate(body.split("\n")):
            found = _defines().match(row)
            if found and found.group(1) == keyword:
                out.append((found.group(2), file, n))
    return out


def _name_at(line: str, character: int) -> str | None:
    for match in pattern("NAME").finditer(line):
        if match.start() <= character <= match.end():
            return match.group()
    return None


def _defines() -> re.Pattern:
    return re.compile(r"^\s*(" + "|".join(DEFINING) + r")\s+(" + pattern("NAME").pattern + ")")


def _uses() -> re.Pattern:
    return re.compile(r"^\s*" + USE + r"\s+(" + pattern("STRING").pattern + ")")


def _files(text: str, path: Path, read: Reader):
    """This file, then every file it uses, breadth first, each once (a cycle of `use` ends); a used
    file only where the checker would read it (a .mnv file inside the sequence's allowed folders)."""
    roots = _roots(path)
    seen = {path.resolve()}
    queue = [(path.resolve(), text)]
    while queue:
        file, body = queue.pop(0)
        yield file, body
        for row in body.split("\n"):
            found = _uses().match(row)
            if not found:
                continue
            used = (file.parent / found.group(1)[1:-1]).resolve()
            if used in seen or used.suffix != ".mnv" or not roots.holds(used):
                continue
            seen.add(used)
            content = read(used)
            if content is not None:
                queue.append((used, content))


def _roots(path: Path) -> Roots:
    """The folders the checker lets this sequence read: its project, the shipped data, the lab's
    allowed folders (its config file, as `maneuver check` reads it)."""
    from maneuver.errors import ManeuverError
    from maneuver.params.lab import load_lab

    try:
        allow = load_lab().allow
    except ManeuverError:  # a broken lab config: the editor's check says so; here, no extra folders
        allow = ()
    return Roots.of(path, allow)


def _location(path: Path, line: int, start: int, end: int) -> lsp.Location:
    return lsp.Location(uri=uris.from_fs_path(str(path)) or str(path),
                        range=lsp.Range(lsp.Position(line, start), lsp.Position(line, end)))
