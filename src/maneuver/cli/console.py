"""The terminal: two rich consoles (stdout, stderr), errors as plain text, verdicts in colour."""

from __future__ import annotations

import os

from maneuver.errors import render


PIPE_WIDTH = 200  # the width tables are laid out to when the output is not a terminal


def consoles():
    """(stdout, stderr) consoles; NO_COLOR in the environment switches colour off. Output that is not
    a terminal (a pipe, a CI log) is never wrapped: a line is as long as it is."""
    import sys

    from rich.console import Console

    no_color = bool(os.environ.get("NO_COLOR"))

    def console(stream, stderr: bool):
        tty = stream.isatty()
        return Console(stderr=stderr, no_color=no_color, highlight=False, soft_wrap=not tty,
                       width=None if tty else PIPE_WIDTH)

    return console(sys.stdout, False), console(sys.stderr, True)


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
