"""The checker's errors on an editor's buffer: the unsaved text is parsed and checked as
`maneuver check` checks a file (plan.check_source: every error at once), and every error becomes an
LSP diagnostic with a 0-based range and its hint.

An error in a file the sequence names (a vehicle, a trace, a used .mnv file) is shown on the string
that names it, with the place in that file as related information.
"""

from __future__ import annotations

from pathlib import Path

from lsprotocol import types as lsp
from pygls import uris

from maneuver.errors import ManeuverError, SourceError, SourceErrors, Span
from maneuver.lang.tokens import pattern
from maneuver.plan import check_source

SOURCE = "maneuver"


def check_text(text: str, path: Path) -> list[SourceError | ManeuverError]:
    """Every error of a sequence's text as the checker reports it; [] when it is fine. The lab's
    config file (params/lab.py: its benches, limits, allowed folders) counts as for `maneuver check`."""
    from maneuver.params.lab import load_lab

    try:
        check_source(text, str(path), lab=load_lab())
    except SourceErrors as e:
        return list(e.errors)
    except ManeuverError as e:
        return [e]
    return []


def diagnostics(text: str, path: Path) -> list[lsp.Diagnostic]:
    try:
        errors = check_text(text, path)
    except Exception as e:  # a bug in the checker must not end the editor's session
        errors = [ManeuverError(f"internal error: {type(e).__name__}: {e} (this is a bug in maneuver)")]
    return [diagnostic(e, text, path) for e in errors]


def span_range(span: Span) -> lsp.Range:
    """A span (1-based line and column, a length) as an LSP range (0-based)."""
    line, col = max(0, span.line - 1), max(0, span.column - 1)
    return lsp.Range(lsp.Position(line, col), lsp.Position(line, col + max(1, span.length)))


def diagnostic(err: ManeuverError, text: str, path: Path) -> lsp.Diagnostic:
    if not isinstance(err, SourceError):
        return lsp.Diagnostic(range=span_range(Span(1, 1, 1)), message=str(err),
                              severity=lsp.DiagnosticSeverity.Error, source=SOURCE)
    message = err.message + (f"\nhint: {err.hint}" if err.hint else "")
    notes = [lsp.DiagnosticRelatedInformation(_location(n), n.message) for n in err.notes]
    if _same_file(err.path, path):
        return lsp.Diagnostic(range=span_range(err.span), message=message, severity=lsp.DiagnosticSeverity.Error,
                              source=SOURCE, related_information=notes or None)
    where = _location(err)
    here = next((n for n in err.notes if _same_file(n.path, path)), None)
    if here is not None:  # an error in a used file: at the call (or the `use`) in this file
        return lsp.Diagnostic(range=span_range(here.span),
                              message=f"{err.path}:{err.span.line}:{err.span.column}: {message}",
                              severity=lsp.DiagnosticSeverity.Error, source=SOURCE,
                              related_information=[lsp.DiagnosticRelatedInformation(where, err.message)] + notes)
    return lsp.Diagnostic(range=naming(text, path, err.path),
                          message=f"{err.path}:{err.span.line}:{err.span.column}: {message}",
                          severity=lsp.DiagnosticSeverity.Error, source=SOURCE,
                          related_information=[lsp.DiagnosticRelatedInformation(where, err.message)])


def _location(err: SourceError) -> lsp.Location:
    return lsp.Location(uri=uris.from_fs_path(str(Path(err.path).resolve())) or err.path, range=span_range(err.span))


def _same_file(a: str, b: Path) -> bool:
    try:
        return Path(a).resolve() == b.resolve()
    except OSError:
        return False


def naming(text: str, path: Path, other: str) -> lsp.Range:
    """The range of the string in `text` that names the file `other` (relative to the sequence's
    folder), or the first line's start."""
    target = Path(other).resolve()
    for n, line in enumerate(text.split("\n")):
        for match in pattern("STRING").finditer(line):
            try:
                named = (path.parent / match.group()[1:-1]).resolve()
            except (OSError, ValueError):
                continue
            if named == target:
                return lsp.Range(lsp.Position(n, match.start()), lsp.Position(n, match.end()))
    return span_range(Span(1, 1, 1))
