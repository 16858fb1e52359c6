"""Names that become paths in a batch's folder: run ids (`runs/<id>/`) and the files a worker sends
back. Each is checked where it is made and again where it is read back (batch.json for
`--rerun-failed`, a worker's answer), so that no name leads out of its folder (docs/security.md).
"""

from __future__ import annotations

import re

from maneuver.errors import ManeuverError

MARKER = ".maneuver-batch"  # in every batch folder maneuver made: only such a folder is cleared for a new batch
MAX_LENGTH = 200
_FILE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9._-]*$")  # what a run writes: result.json, recording.csv, ...
VERDICTS = ("passed", "failed", "aborted", "error")


class UnsafeName(ManeuverError):
    """A run id or a file name that cannot name a folder or a file of the batch."""


def _shown(name: str) -> str:
    return name.encode("unicode_escape").decode("ascii")


def id_problem(rid: object) -> str | None:
    """Why `rid` cannot be a run's folder name, or None."""
    if not isinstance(rid, str) or not rid:
        return "a run id is a non-empty text"
    if len(rid) > MAX_LENGTH:
        return f"a run id has at most {MAX_LENGTH} characters"
    if rid in (".", ".."):
        return "'.' and '..' name no folder of their own"
    if "/" in rid or "\\" in rid:
        return "a run id holds no path separator"
    if any(ord(ch) < 32 or 127 <= ord(ch) < 160 for ch in rid):
        return "a run id holds no control character"
    return None


def check_id(rid: object, where: str) -> str:
    """`rid` if it can name a run's folder; else UnsafeName saying where it comes from."""
    problem = id_problem(rid)
    if problem is not None:
        raise UnsafeName(f"{where}: the run id '{_shown(str(rid))}' cannot name a folder: {problem}")
    return rid  # type: ignore[return-value]


def file_problem(name: object) -> str | None:
    """Why a worker's file `name` cannot be written into its run's folder, or None."""
    if not isinstance(name, str) or len(name) > MAX_LENGTH or not _FILE.match(name):
        return (f"'{_shown(str(name))}' is not a plain file name (letters, digits, '.', '_', '-'; "
                "not starting with '.')")
    return None


def outcome_problem(res: object, rid: str) -> str | None:
    """Why a worker's answer for the run `rid` cannot be merged, or None: a dict with this id, a
    known verdict, text, numbers, and files of plain names with bytes."""
    if not isinstance(res, dict):
        return "the answer is not a record"
    if res.get("id") != rid:
        return f"the answer is for another run ('{_shown(str(res.get('id')))}')"
    if res.get("verdict") not in VERDICTS or not isinstance(res.get("message", ""), str):
        return "the answer has no known verdict"
    if not all(isinstance(res.get(k, 0.0), (int, float)) for k in ("duration_s", "wall_s")):
        return "the answer's times are not numbers"
    files = res.get("files", {})
    if not isinstance(files, dict):
        return "the answer's files are not a table"
    for name, data in files.items():
        problem = file_problem(name)
        if problem is not None or not isinstance(data, bytes):
            return problem or f"the file '{name}' is not bytes"
    return None
