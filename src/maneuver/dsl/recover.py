"""Every syntax error of a file at once: after an error the parse goes on at the next statement.

The line an error stands on is replaced by a stand-in that means nothing and fits where the line
stands (a `wait` among a step's statements, a condition in a monitor block, an empty `repeat 1:` or
a step for a block's opener, a blank line at the top level), and the text is parsed again. The
stand-ins keep every other line and column where it was, so each error points into the file as
written. A stand-in that itself fails (a block left empty) ends the search: what follows would be
an echo of the first error, not an error of its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from maneuver.dsl.parser import parse
from maneuver.dsl.syntax import enclosing
from maneuver.errors import SourceError
from maneuver.model import sequence as m

MAX_ERRORS = 50  # a file this broken has shown what is wrong with it (each error costs a parse)


@dataclass
class Parsed:
    """A parse that went on after its errors: the sequence (with stand-ins for the lines in error,
    None when the file could not be mended) and every error, in the order of the file."""

    sequence: m.Sequence | None
    errors: list[SourceError] = field(default_factory=list)
    holes: frozenset[int] = frozenset()  # the lines replaced by a stand-in


def _indent(row: str) -> str:
    return row[:len(row) - len(row.lstrip(" \t"))]


def _opener(row: str) -> bool:
    code = row.split("#", 1)[0].rstrip() if '"' not in row else row.rstrip()
    return code.endswith(":")


def stand_in(lines: list[str], n: int, indentation: bool) -> str:
    """What replaces line n (1-based): nothing that could fail where it stands."""
    row = lines[n - 1]
    if indentation or not row.strip():
        return ""  # a line at a wrong indentation leaves its block as it was
    ind, where = _indent(row), enclosing(lines, n)
    if where is None:
        return f"step _line_{n}:" if _opener(row) else ""
    if _opener(row):
        return ind + "repeat 1:"
    if where == "monitor":
        return ind + "speed >= 0 km/h else warn"
    return ind + "wait 1 s"


def parse_all(text: str, path: str | Path = "<string>") -> Parsed:
    """Parse, and after an error go on at the next statement: every error of the text."""
    path = str(path)
    lines = text.split("\n")
    errors: list[SourceError] = []
    holes: set[int] = set()
    while len(errors) < MAX_ERRORS:
        try:
            seq = parse("\n".join(lines), path)
        except SourceError as e:
            line = e.span.line
            if line in holes or not 0 < line <= len(lines) or (holes and "end of file" in e.message):
                return Parsed(None, _sorted(errors), frozenset(holes))  # an echo of an error already shown
            errors.append(type(e)(path, e.span, e.message, e.hint, source=text))
            holes.add(line)
            lines[line - 1] = stand_in(lines, line, "indent" in e.message or e.message.startswith("tab "))
            continue
        return Parsed(replace(seq, source=text) if holes else seq, _sorted(errors), frozenset(holes))
    return Parsed(None, _sorted(errors), frozenset(holes))


def _sorted(errors: list[SourceError]) -> list[SourceError]:
    return sorted(errors, key=lambda e: (e.span.line, e.span.column))
