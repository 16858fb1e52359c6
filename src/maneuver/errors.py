"""The one exception tree of maneuver.

    ManeuverError
    +-- SourceError            a file a user wrote is wrong; carries path, line, column
    |   +-- SequenceSyntaxError    the .mnv text does not parse
    |   +-- SequenceSemanticError  it parses but means something impossible (wrong unit, V2 >= V1)
    |   +-- ConfigFileError        a vehicle or bench file (TOML) is malformed or out of range
    |   +-- SourceNote             not an error: where one came from (a call, a value's origin)
    +-- SourceErrors           several SourceErrors found in one pass, reported together
    +-- PluginNotFound         a bench (or other plug-in) name nobody provides
    +-- BenchError             the bench misbehaved
    |   +-- BenchInitError         it cannot start, or refuses what it cannot do
    +-- RunAborted             a monitor, a limit or the user stopped the run
        +-- BenchFault             the adapter lost the bench

Foreign errors are wrapped with ``raise ... from e`` so their cause stays visible to developers,
while users see only `render(error)`: the one rendering of an error, in every command and record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from maneuver.limits import MAX_ERRORS_SHOWN, MAX_FILE_BYTES, Unreadable, read_text


class ManeuverError(Exception):
    """Base of every error maneuver raises on purpose."""


@dataclass(frozen=True, slots=True)
class Span:
    """A place in a source file: 1-based line and column, and the length to underline."""

    line: int
    column: int
    length: int = 1
    # text from elsewhere than the sequence's own file (a used file, a parameter's value): where it
    # is, and the notes an error there adds (the call, the value's origin). Not part of equality.
    origin: "Origin | None" = field(default=None, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Origin:
    path: str | None  # the file the span is in; None: the sequence's own
    source: str | None  # that file's text
    notes: tuple["SourceError", ...] = ()  # rendered after an error at the span (kind 'note')
    calls: tuple[tuple[str, str | None, int], ...] = ()  # (procedure, file of the call, its line), innermost first
    # the procedure's parameters as the call gives them: (line, column, length, the value's text),
    # so that a statement's text reads as it runs ('hold 100 km/h for 5 min', not 'hold speed for time')
    values: tuple[tuple[int, int, int, str], ...] = ()


class SourceError(ManeuverError):
    kind = "error"

    def __init__(self, path: str | Path, span: Span, message: str, hint: str | None = None,
                 source: str | None = None):
        self.path = str(path)
        self.span = span
        self.message = message
        self.hint = hint
        self.source = source
        self.notes: tuple[SourceError, ...] = ()
        super().__init__(message)  # rendered when shown (__str__), not when raised: thousands are cheap

    def __str__(self) -> str:
        return self.render()

    def source_line(self) -> str | None:
        text = self.source
        if text is None:
            try:
                text = Path(self.path).read_text(encoding="utf-8", errors="replace")
            except OSError:
                return None
        if not text:
            return None
        lines = text.split("\n")  # lines as lark and tomllib count them: at \n only
        if 1 <= self.span.line <= len(lines):
            return lines[self.span.line - 1].rstrip("\r")
        return None

    def render(self) -> str:
        head = f"{self.path}:{self.span.line}:{self.span.column}: {self.kind}: {self.message}"
        out = [printable(head)]
        line = self.source_line()
        if line is not None:
            line = line.expandtabs(1)
            col = max(1, min(self.span.column, len(line) + 1))
            line, col = _around(line, col)
            width = max(1, min(self.span.length, len(line) - col + 1))
            # the caret stands under the escaped text: its column counts the escapes before it
            before, marked = printable(line[:col - 1]), printable(line[col - 1:col - 1 + width])
            out.append(f"    {before}{printable(line[col - 1:])}")
            out.append("    " + " " * len(before) + "^" + "~" * (max(1, len(marked)) - 1))
        if self.hint:
            out.append(printable(f"    hint: {self.hint}"))
        out.extend(n.render() for n in self.notes)
        return "\n".join(out)


SHOWN_CHARS = 200  # of a source line: a longer one is shown around the error, cut with "..."


def _around(line: str, col: int) -> tuple[str, int]:
    """A line no longer than SHOWN_CHARS around column `col` (1-based), and the column in it."""
    if len(line) <= SHOWN_CHARS:
        return line, col
    start = max(0, min(col - 1 - SHOWN_CHARS // 3, len(line) - SHOWN_CHARS))
    end = start + SHOWN_CHARS
    head, tail = ("..." if start > 0 else ""), ("..." if end < len(line) else "")
    return head + line[start:end] + tail, col - start + len(head)


def printable(text: str) -> str:
    """Text for a terminal: control characters (an escape sequence could rewrite the screen) shown
    escaped, as \\x1b; newlines stay, tabs are the caller's."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() or ch in "\n\t" else ch.encode("unicode_escape").decode("ascii")
                   for ch in text)


class SequenceSyntaxError(SourceError):
    pass


class SequenceSemanticError(SourceError):
    pass


class ConfigFileError(SourceError):
    pass


class SourceNote(SourceError):
    """Where an error came from: the call of the procedure it is in, the origin of a value."""

    kind = "note"


def located(span: Span, path: str, source: str | None, message: str, hint: str | None = None) -> SourceError:
    """An error at a span of the sequence `path` (text `source`), or of the file its origin names,
    with the origin's notes."""
    origin = span.origin
    if origin is None:
        return SequenceSemanticError(path, span, message, hint, source=source)
    err = SequenceSemanticError(origin.path or path, span, message, hint,
                                source=origin.source if origin.path else source)
    err.notes = origin.notes
    return err


class SourceErrors(ManeuverError):
    """Several source errors found in one pass; each is rendered on its own, the same one once, and
    at most MAX_ERRORS_SHOWN of one file (`not_shown`: errors of the first file left out already)."""

    def __init__(self, errors: list[SourceError], not_shown: int = 0):
        self.errors = list(errors)
        self.not_shown = not_shown
        super().__init__(f"{len(self.errors) + not_shown} errors")

    def __str__(self) -> str:
        return self.render()

    def render(self) -> str:
        seen: set[tuple] = set()
        shown: dict[str, int] = {}
        hidden: dict[str, int] = {self.errors[0].path: self.not_shown} if self.errors and self.not_shown else {}
        out = []
        for e in self.errors:
            key = (e.path, e.span, e.message)
            if key in seen:
                continue
            seen.add(key)
            if shown.get(e.path, 0) >= MAX_ERRORS_SHOWN:
                hidden[e.path] = hidden.get(e.path, 0) + 1
                continue
            shown[e.path] = shown.get(e.path, 0) + 1
            out.append(e.render())
        out += [f"{path}: {n} more error{'s' if n > 1 else ''} not shown (limit MAX_ERRORS_SHOWN)"
                for path, n in hidden.items() if n]
        return "\n".join(out)


class PluginNotFound(ManeuverError):
    pass


class BenchError(ManeuverError):
    pass


class BenchInitError(BenchError):
    pass


class RunAborted(ManeuverError):
    """A run stopped before its end: a monitor tripped, the bench failed, or the user interrupted.
    `reaction` says how the bench is brought to rest: "stop" (the controlled stop), "hold" (hold
    the speed first), "emergency" (the emergency ramp)."""

    def __init__(self, reason: str, time_s: float | None = None, reaction: str = "stop"):
        self.reason = reason
        self.time_s = time_s
        self.reaction = reaction
        super().__init__(reason)


class BenchFault(RunAborted):
    """The bench adapter lost the bench (watchdog, fault bit, implausible value): it cannot be driven."""

    def __init__(self, reason: str, time_s: float | None = None):
        super().__init__(reason, time_s, "emergency")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM: the run takes the controlled stop."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(reason)


def render(e: BaseException) -> str:
    """An error as a user reads it: a source error with path:line:col, its line and a caret (several,
    each so); anything else as 'error: message'."""
    if isinstance(e, (SourceError, SourceErrors)):
        return e.render()
    return f"error: {e}"


def read_user_file(path, what: str, max_bytes: int = MAX_FILE_BYTES) -> str:
    """A file a user names (vehicle, bench, trace, road profile), read no further than its limit, or a
    located ConfigFileError (its line is not echoed: it may not be text)."""
    try:
        return read_text(path, max_bytes)
    except FileNotFoundError:
        raise ConfigFileError(str(path), Span(1, 1, 1), f"{what} file not found", source="") from None
    except Unreadable as e:
        raise ConfigFileError(str(path), Span(e.line, e.column, 1), f"cannot read the {what} file: {e}",
                              source="") from None
    except OSError as e:
        raise ConfigFileError(str(path), Span(1, 1, 1), f"cannot read the {what} file: {e.strerror or e}",
                              source="") from None
