"""Verdicts and the one table of exit codes that every command and report shares.

A run's verdict is passed, failed or aborted; a batch adds the verdicts of runs that did not run
(error: could not start; not applicable: the pair does not apply) and drifted (figures moved away
from the baseline). `maneuver check` and bad input exit with the code of "error".
"""

from __future__ import annotations

EXIT_CODES = {"passed": 0, "not applicable": 0, "failed": 1, "drifted": 1, "aborted": 2, "error": 2}
EXIT_OK = EXIT_CODES["passed"]
EXIT_BAD = EXIT_CODES["error"]  # bad input, an aborted run, a refused command


def worst(verdicts) -> str:
    """The verdict that decides the exit code of several (the first of the highest code)."""
    return max(verdicts, key=EXIT_CODES.__getitem__, default="passed")
