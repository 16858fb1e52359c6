"""What `maneuver run` and `maneuver regress` call when their files are written: record the run or
the batch in the results database. Never fails them: result.json is the record, the exit code is
its verdict's, and a database that cannot be written (or a stop while it is written) is a warning
on stderr that names the database.
"""

from __future__ import annotations

import json
import socket
from datetime import datetime, timezone
from pathlib import Path

from maneuver.history.location import Target, choose


def _engine(tgt: Target):
    from maneuver.history.schema import connect

    if tgt.path is not None:
        tgt.path.parent.mkdir(parents=True, exist_ok=True)
    return connect(tgt.url, tgt.display)


def _why(e: BaseException) -> str:
    if isinstance(e, KeyboardInterrupt):
        return getattr(e, "reason", "interrupted")
    text = str(getattr(e, "orig", None) or e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0] if text else ''}"


def _when(epoch_s: float) -> datetime:
    return datetime.fromtimestamp(epoch_s, timezone.utc)


def record_run(args, out_dir: Path, out, err, started: float, wall_s: float) -> None:
    """`maneuver run`: the run in out_dir, under the id a batch would give it (the sequence's file
    name, and with --vehicle the vehicle's: coastdown__sedan_1600)."""
    tgt = choose(args.no_db, args.db)
    if tgt is None:
        return
    from maneuver.history.record import RunContext, write_run  # SQLAlchemy: only when there is a database

    run_id = args.file.stem + (f"__{Path(args.vehicle).stem}" if args.vehicle else "")
    try:
        result = json.loads((out_dir / "result.json").read_text(encoding="utf-8"))
        ctx = RunContext(run_id=run_id, started=_when(started), host=socket.gethostname(), cwd=Path.cwd(),
                         folder=str(out_dir.resolve()), wall_s=round(wall_s, 3))
        engine = _engine(tgt)
        try:
            pk = write_run(engine, result, ctx)
        finally:
            engine.dispose()
    except (Exception, KeyboardInterrupt) as e:  # the run's files are complete whatever happens here
        err.file.write(f"warning: results database {tgt.display}: the run is not recorded ({_why(e)}); "
                       f"its files in {out_dir} are complete\n")
        return
    if not args.quiet:
        out.print(f"history: run {pk} ({run_id}) in {tgt.display}", markup=False, highlight=False, soft_wrap=True)


def record_batch(args, out_dir: Path, out, err, started: float, matrix=None, matrix_path: str = "") -> None:
    """`maneuver regress`: the batch in out_dir (batch.json, timing.json and each run's result.json),
    into --db, else the matrix's `db` (a path relative to the matrix's folder, or a URL), else the
    default database."""
    base = Path(matrix_path).parent if matrix_path else None
    tgt = choose(args.no_db, args.db, getattr(matrix, "db", None), base)
    if tgt is None:
        return
    from maneuver.history.record import BatchContext, begin_batch, write_batch_runs  # only with a database

    pk = None
    try:
        batch = json.loads((out_dir / "batch.json").read_text(encoding="utf-8"))
        timing = json.loads((out_dir / "timing.json").read_text(encoding="utf-8"))
        ctx = BatchContext(started=_when(started), host=socket.gethostname(), folder=str(out_dir.resolve()),
                           wall_s=timing.get("wall_s"),
                           matrix_path=str(Path(matrix_path).resolve()) if matrix_path else None)
        engine = _engine(tgt)
        try:
            pk = begin_batch(engine, batch, ctx)
            write_batch_runs(engine, pk, batch, out_dir, ctx, timing.get("runs"))
            _morning_index(engine, pk, batch, out_dir, started)
        finally:
            engine.dispose()
    except (Exception, KeyboardInterrupt) as e:  # the batch's folder is complete whatever happens here
        what = ("the batch is not recorded" if pk is None else
                f"batch {pk} is recorded in part, marked incomplete (each run in it is whole)")
        err.file.write(f"warning: results database {tgt.display}: {what} ({_why(e)}); its folder {out_dir} is "
                       f"complete\n")
        return
    if not args.quiet:
        out.print(f"history: batch {pk} in {tgt.display}", markup=False, highlight=False, soft_wrap=True)


def _morning_index(engine, batch_pk: int, batch: dict, out_dir: Path, started: float) -> None:
    """index.html again, now with the nights before from the database: new failures, the inputs that
    changed under each run, the trends of the key figures (history/morning.py)."""
    from maneuver.history.morning import morning
    from maneuver.regress.batch import page_context
    from maneuver.regress.outputs import write_index

    with engine.connect() as conn:
        history = morning(conn, batch_pk)
    write_index(out_dir, batch, page_context(started), history)
