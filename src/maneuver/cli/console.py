"""The terminal: two rich consoles (stdout, stderr), errors as plain text, verdicts in colour."""

from __future__ import annotations

import os

from maneuver.errors import render


def consoles():
    """(stdout, stderr) consoles; NO_COLOR in the environment switches colour off."""
    from rich.console import Console

    no_color = bool(os.environ.get("NO_COLOR"))
    return Console(no_color=no_color, highlight=False), Console(stderr=True, no_color=no_color, highlight=False)


def print_errors(err, console) -> None:
    # plain text, never wrapped or styled: editors and CI parse path:line:col
    stream = console.file
    stream.write(render(err) + "\n")
    stream.flush()


_STYLE = {"passed": "green", "failed": "red", "aborted": "bold red", "skipped": "dim", "not evaluated": "yellow",
          "not judged": "dim", "missing": "red"}


def verdict_text(v: str):
    from rich.text import Text

    return Text(v, style=_STYLE.get(v, ""))
