"""`maneuver history list | show | trend | diff`, and the --db / --no-db options of run and regress.

Nothing here imports SQLAlchemy until a command runs: `maneuver check` starts as fast as before.
Exit codes: 0 shown, 2 a database that cannot be read or a batch, run or figure it does not have.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from maneuver.history.location import default_db

EXIT_OK, EXIT_BAD = 0, 2


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"not a count: '{text}' (1 or more)")
    return n


def add_db_options(p: argparse.ArgumentParser, matrix: bool = False) -> None:
    """--db PATH|URL and --no-db on `run` (matrix=False) and `regress`."""
    g = p.add_mutually_exclusive_group()
    where = "the matrix's db, else " if matrix else ""
    g.add_argument("--db", metavar="PATH|URL",
                   help=f"record into this results database: a SQLite file, or postgresql://USER@HOST/NAME "
                        f"(default: {where}$XDG_DATA_HOME/maneuver/results.sqlite, else "
                        f"~/.local/share/maneuver/results.sqlite)")
    g.add_argument("--no-db", action="store_true", help="record nothing in the results database")


def add_parser(sub) -> argparse.ArgumentParser:
    h = sub.add_parser("history", help="recorded runs and batches: list, trends, what changed (docs/regression.md)")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--db", metavar="PATH|URL",
                        help="the results database (default: $XDG_DATA_HOME/maneuver/results.sqlite, else "
                             "~/.local/share/maneuver/results.sqlite)")
    hs = h.add_subparsers(dest="history_command", required=True)
    ls = hs.add_parser("list", parents=[common], help="the recent batches, and the recent runs outside a batch")
    ls.add_argument("--last", type=_count, default=10, metavar="N", help="how many of each (default 10)")
    sh = hs.add_parser("show", parents=[common], help="one batch's runs")
    sh.add_argument("batch", help="its number, latest, latest~N, a batch name (nightly, nightly~1) or a time stamp")
    tr = hs.add_parser("trend", parents=[common], help="one run's key figure over the recorded runs")
    tr.add_argument("run_id", help="the run's id, e.g. coastdown__sedan_1600")
    tr.add_argument("figure", help="a key figure: its full name, a glob (*/fit/f0_N), or a part of it (f0_N)")
    tr.add_argument("--last", type=_count, default=30, metavar="N", help="the last N recorded runs (default 30)")
    tr.add_argument("--png", type=Path, metavar="FILE", help="also plot it into this PNG")
    df = hs.add_parser("diff", parents=[common],
                       help="from batch A to batch B: new failures, fixed, drifted figures, changed input files")
    df.add_argument("batch_a")
    df.add_argument("batch_b")
    return h


def main(args, out, err) -> int:
    """Run a history command; `out` and `err` are the CLI's consoles (their files are written plainly)."""
    from sqlalchemy.exc import SQLAlchemyError

    from maneuver.history import views
    from maneuver.history.location import target
    from maneuver.history.query import open_for_reading
    from maneuver.history.schema import HistoryError

    tgt = target(args.db) if args.db else target(default_db())
    command = {"list": views.list_text, "show": views.show_text, "trend": views.trend_text,
               "diff": views.diff_text}[args.history_command]
    try:
        engine = open_for_reading(tgt)
        try:
            with engine.connect() as conn:
                text = command(conn, args)
        finally:
            engine.dispose()
    except HistoryError as e:
        err.file.write(f"error: {e}\n")
        return EXIT_BAD
    except SQLAlchemyError as e:
        first = str(getattr(e, "orig", None) or e).strip().splitlines()[0]
        err.file.write(f"error: cannot read the results database {tgt.display}: {first}\n")
        return EXIT_BAD
    except OSError as e:  # the PNG's folder cannot be written
        err.file.write(f"error: {e}\n")
        return EXIT_BAD
    out.file.write(text)
    out.file.flush()
    return EXIT_OK
