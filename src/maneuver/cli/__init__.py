"""Command line: `maneuver check | run | ctl | regress | history | report | plot | dyno-sim | fmt | lsp`.

Exit codes (record/verdicts.py): 0 every check passed, 1 a check failed, 2 bad input or an aborted
run. No traceback reaches a user: every ManeuverError is rendered once (errors.render), as
path:line:col with the line and a caret for a file's error. Each command's module is imported only
when it runs, so that `maneuver check` starts in a fraction of a second.
"""

from __future__ import annotations

import importlib
import sys

from maneuver import stopping
from maneuver.cli.console import consoles, print_errors
from maneuver.cli.parser import parser
from maneuver.errors import ManeuverError
from maneuver.record.verdicts import EXIT_BAD

#: command -> the module:function that does it
COMMANDS = {
    "check": "maneuver.cli.tools:cmd_check",
    "run": "maneuver.cli.run:cmd_run",
    "regress": "maneuver.cli.regress:cmd_regress",
    "history": "maneuver.cli.tools:cmd_history",
    "report": "maneuver.cli.tools:cmd_report",
    "plot": "maneuver.cli.tools:cmd_plot",
    "dyno-sim": "maneuver.cli.tools:cmd_dyno_sim",
    "fmt": "maneuver.cli.fmt:cmd_fmt",
    "lsp": "maneuver.cli.lsp:cmd_lsp",
    "ctl": "maneuver.cli.ctl:cmd_ctl",
}


def _warn_stale_hot_loop(err) -> None:
    """In a checkout, an edit to a compiled module's source does nothing until it is built again."""
    from maneuver import hot_loop

    for src in hot_loop.stale():
        err.file.write(f"warning: {src} changed after it was compiled; the old build runs until "
                       f"`pip install -e .` builds it again\n")


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    out, err = consoles()
    stopping.install()
    if args.command in ("run", "regress"):
        _warn_stale_hot_loop(err)
    module, _, name = COMMANDS[args.command].partition(":")
    try:
        return getattr(importlib.import_module(module), name)(args, err, out)
    except ManeuverError as e:
        print_errors(e, err)
        return EXIT_BAD
    except KeyboardInterrupt as e:
        err.file.write(f"{getattr(e, 'reason', 'interrupted')}\n")
        return EXIT_BAD
    except Exception as e:  # a bug: a message, never a traceback, and no claim about files it cannot know
        err.file.write(f"internal error: {type(e).__name__}: {e}\nthis is a bug in maneuver\n")
        return EXIT_BAD


if __name__ == "__main__":
    sys.exit(main())
