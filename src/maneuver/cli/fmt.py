"""`maneuver fmt FILE|DIR... [--check] [--diff]`: the canonical layout (lang/fmt.py).

Without options each file is rewritten in place (atomically) when its layout changes; `--check`
writes nothing and exits 1 if any file would change (for CI); `--diff` writes nothing and prints
what would change. A folder stands for every .mnv file under it; `-` reads stdin and writes stdout.
"""

from __future__ import annotations

import difflib
import os
import sys
import tempfile
from pathlib import Path

from maneuver.cli.console import print_errors
from maneuver.dsl.parser import read_source
from maneuver.errors import ManeuverError
from maneuver.limits import MAX_SEQUENCE_BYTES, Unreadable, text_of
from maneuver.record.verdicts import EXIT_BAD, EXIT_CODES, EXIT_OK

EXIT_WOULD_CHANGE = EXIT_CODES["failed"]


def cmd_fmt(args, err, out) -> int:
    from maneuver.lang.fmt import format_text

    if [str(f) for f in args.files] == ["-"]:
        return _stdin(format_text, err)
    files, missing = _expand(args.files)
    worst = EXIT_OK
    for f in missing:
        err.file.write(f"error: {f}: no such file or folder\n")
        worst = EXIT_BAD
    changed = 0
    for f in files:
        try:
            text = read_source(f)  # within the sequence's limit; a FIFO or a device refused, not waited on
            new = format_text(text, str(f))
        except ManeuverError as e:
            print_errors(e, err)
            worst = EXIT_BAD
            continue
        if new == text:
            continue
        changed += 1
        if args.diff:
            out.file.write(_diff(text, new, str(f)))
        if args.check:
            err.file.write(f"would reformat {f}\n")
        elif not args.diff:
            _write(f, new)
            err.file.write(f"reformatted {f}\n")
    if args.check and changed and worst == EXIT_OK:
        worst = EXIT_WOULD_CHANGE
    verb = "would be reformatted" if args.check or args.diff else "reformatted"
    err.file.write(f"{changed} of {len(files)} file(s) {verb}\n")
    return worst


def _diff(old: str, new: str, name: str) -> str:
    lines = difflib.unified_diff(old.splitlines(True), new.splitlines(True), name, f"{name} (formatted)")
    return "".join(x if x.endswith("\n") else x + "\n\\ No newline at end of file\n" for x in lines)


def _stdin(format_text, err) -> int:
    try:
        text = text_of(sys.stdin.buffer.read(MAX_SEQUENCE_BYTES + 1), MAX_SEQUENCE_BYTES)  # as a file is read
    except Unreadable as e:
        err.file.write(f"<stdin>:{e.line}:{e.column}: error: {e}\n")
        return EXIT_BAD
    try:
        sys.stdout.write(format_text(text, "<stdin>"))
    except ManeuverError as e:
        print_errors(e, err)
        return EXIT_BAD
    return EXIT_OK


def _expand(paths: list[Path]) -> tuple[list[Path], list[Path]]:
    files, missing = [], []
    for p in paths:
        if p.is_dir():
            files.extend(sorted(q for q in p.rglob("*.mnv") if q.is_file()))
        elif p.exists():  # a FIFO or a device too: read_source says what it is
            files.append(p)
        else:
            missing.append(p)
    return files, missing


def _write(path: Path, text: str) -> None:
    """Replace the file in one step: a reader sees the old text or the new, never half of one."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.chmod(tmp, path.stat().st_mode & 0o7777)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
