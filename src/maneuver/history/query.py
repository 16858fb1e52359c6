"""Reading the results database: batches by a name a person types, a run's figure over time, and
what changed between two batches (new failures, fixed, drifted figures, changed inputs).

This is the API for anything that shows history (the CLI, an index page); it returns plain data.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from datetime import datetime, timezone
from fnmatch import fnmatchcase

from sqlalchemy import select
from sqlalchemy.engine import Connection, Engine, Row

from maneuver.history import schema as t
from maneuver.history.location import Target
from maneuver.regress import baseline
from maneuver.regress.matrix import Tolerance, tolerance_for

FAILING = ("failed", "aborted", "error")
JUDGED = ("passed", "failed")  # runs whose figures a comparison may use (as a baseline does)


def open_for_reading(target: Target) -> Engine:
    """The database, which must exist: a SQLite file nothing has recorded into yet is an error."""
    if target.path is not None and not target.path.is_file():
        raise t.HistoryError(f"{target.display}: no results database (nothing has been recorded there yet)")
    return t.connect(target.url, target.display)


def utc(dt: datetime) -> datetime:
    return dt.replace(tzinfo=timezone.utc) if dt.tzinfo is None else dt.astimezone(timezone.utc)


def stamp(dt: datetime) -> str:
    """How a time is shown and typed: 2025-06-01T02:00:13Z."""
    return utc(dt).strftime("%Y-%m-%dT%H:%M:%SZ")


def _natural(name: str) -> list:
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", name)]


# ---- batches by name ----------------------------------------------------------------------------

def resolve_batch(conn: Connection, ref: str) -> Row:
    """A batch named as a person types it: its number (`12`), `latest`, `latest~1` (the one before),
    a batch name (`nightly`, `nightly~2`: the latest of that name, and before), or a time stamp or
    its beginning (`2025-06-01T02`), which must name one batch."""
    ref = ref.strip()
    head, sep, back = ref.partition("~")
    if sep and not back.isdigit():
        raise t.HistoryError(f"'{ref}': after ~ comes how many batches back, e.g. latest~1")
    steps_back = int(back) if sep else 0
    order = (t.batches.c.started.desc(), t.batches.c.id.desc())
    if head.isdigit() and not sep:
        row = conn.execute(select(t.batches).where(t.batches.c.id == int(head))).first()
        if row is None:
            raise t.HistoryError(f"no batch {head} in the database")
        return row
    if head == "latest" or conn.execute(select(t.batches.c.id).where(t.batches.c.name == head)).first():
        q = select(t.batches).order_by(*order).offset(steps_back).limit(1)
        row = conn.execute(q if head == "latest" else q.where(t.batches.c.name == head)).first()
        if row is None:
            raise t.HistoryError(f"'{ref}': there are not {steps_back + 1} batches" +
                                 ("" if head == "latest" else f" named '{head}'"))
        return row
    hits = [r for r in conn.execute(select(t.batches).order_by(*order)) if stamp(r.started).startswith(head)]
    if len(hits) == 1 and not sep:
        return hits[0]
    if not hits:
        raise t.HistoryError(f"no batch '{ref}': give its number, latest, latest~N, a batch name or a time stamp "
                             f"(maneuver history list shows them)")
    raise t.HistoryError(f"'{ref}' names {len(hits)} batches: " +
                         ", ".join(f"{r.id} ({stamp(r.started)})" for r in hits[:6]) + "; give its number")


def recent(conn: Connection, last: int) -> tuple[list[Row], list[Row]]:
    """The last batches and the last runs outside a batch, newest first."""
    b = conn.execute(select(t.batches).order_by(t.batches.c.started.desc(), t.batches.c.id.desc()).limit(last))
    r = conn.execute(select(t.runs).where(t.runs.c.batch_id.is_(None))
                     .order_by(t.runs.c.started.desc(), t.runs.c.id.desc()).limit(last))
    return list(b), list(r)


def batch_runs(conn: Connection, batch_pk: int) -> list[Row]:
    return list(conn.execute(select(t.runs).where(t.runs.c.batch_id == batch_pk).order_by(t.runs.c.id)))


# ---- a figure over time -------------------------------------------------------------------------

def matching(names, pattern: str) -> list[str]:
    """The figures a person means: the exact name; else a glob (`*/fit/f0_N`); else every figure with
    these path parts (`f0_N` is each coastdown's fitted f0 and its statistics' mean and stdev)."""
    names = set(names)
    if pattern in names:
        return [pattern]
    if any(ch in pattern for ch in "*?["):
        hits = [n for n in names if fnmatchcase(n, pattern)]
    else:
        p = pattern.strip("/")
        hits = [n for n in names if n.endswith("/" + p) or f"/{p}/" in f"/{n}/"]
    return sorted(hits, key=_natural)


@dataclass
class Trend:
    run_id: str
    figures: list[str]
    units: dict[str, str]
    points: list[dict] = field(default_factory=list)  # oldest first: run, batch, started, verdict, software, values


def trend(conn: Connection, run_id: str, figure: str, last: int = 30) -> Trend:
    rows = list(conn.execute(select(t.runs).where(t.runs.c.run_id == run_id)
                             .order_by(t.runs.c.started.desc(), t.runs.c.id.desc()).limit(last)))
    if not rows:
        known = sorted({r for (r,) in conn.execute(select(t.runs.c.run_id).distinct())})
        near = [k for k in known if run_id in k or k in run_id][:8] or known[:8]
        raise t.HistoryError(f"no recorded run '{run_id}'" + (f"; recorded runs include: {', '.join(near)}"
                                                              if near else "; nothing is recorded yet"))
    rows.reverse()
    by_run: dict[int, dict] = {r.id: {} for r in rows}
    units: dict[str, str] = {}
    q = select(t.figures).where(t.figures.c.run_pk.in_(list(by_run)))
    for f in conn.execute(q):
        by_run[f.run_pk][f.name] = f.value if f.value is not None else f.text
        units[f.name] = f.unit
    names = matching(units, figure)
    if not names:
        some = sorted(units, key=_natural)
        raise t.HistoryError(f"run '{run_id}' has no figure '{figure}'" +
                             (f"; its figures include: {', '.join(some[:10])}" if some else " (it recorded none)"))
    out = Trend(run_id, names, {n: units[n] for n in names})
    for r in rows:
        out.points.append({"run": r.id, "batch": r.batch_id, "started": utc(r.started), "verdict": r.verdict,
                           "software": (r.software_version, r.code_hash),
                           "values": {n: by_run[r.id].get(n) for n in names}})
    return out


# ---- two batches --------------------------------------------------------------------------------

@dataclass
class BatchSide:
    batch: Row
    runs: dict[str, Row]
    figures: dict[str, dict]
    inputs: dict[str, dict[tuple[str, str], str | None]]


def _side(conn: Connection, batch: Row) -> BatchSide:
    runs = {r.run_id: r for r in batch_runs(conn, batch.id)}
    pk_to_id = {r.id: rid for rid, r in runs.items()}
    figs: dict[str, dict] = {rid: {} for rid in runs}
    files: dict[str, dict] = {rid: {} for rid in runs}
    if pk_to_id:
        for f in conn.execute(select(t.figures).where(t.figures.c.run_pk.in_(list(pk_to_id)))):
            figs[pk_to_id[f.run_pk]][f.name] = f.value if f.value is not None else f.text
        for i in conn.execute(select(t.inputs).where(t.inputs.c.run_pk.in_(list(pk_to_id)))):
            files[pk_to_id[i.run_pk]][(i.role, i.path)] = i.sha256
    return BatchSide(batch, runs, figs, files)


@dataclass
class Diff:
    a: Row
    b: Row
    new_failures: list[tuple[str, str | None, Row]]  # run id, verdict in A (None: not in A), its row in B
    fixed: list[tuple[str, Row, Row]]
    still_failing: list[str]
    new_runs: list[str]
    gone_runs: list[str]
    drifts: dict[str, list[dict]]  # baseline.compare's: figure, old, new, tolerance, why
    input_changes: list[dict]  # role, path, old, new (sha256 or None), runs
    run_causes: dict[str, str]  # a drifted or newly failing run: what changed under it
    units: dict[str, str]


def _tolerance(batch: Row):
    parsed = {k: Tolerance(**v) for k, v in json.loads(batch.tolerances or "{}").items()}
    return lambda figure: tolerance_for(parsed, figure)


def _input_changes(a: BatchSide, b: BatchSide, common: list[str]) -> tuple[list[dict], dict[str, list[str]]]:
    grouped: dict[tuple, list[str]] = {}
    per_run: dict[str, list[str]] = {}
    for rid in common:
        fa, fb = a.inputs[rid], b.inputs[rid]
        for key in list(fa) + [k for k in fb if k not in fa]:
            old, new = fa.get(key, "absent"), fb.get(key, "absent")
            if old != new:
                grouped.setdefault((key[0], key[1], old, new), []).append(rid)
                per_run.setdefault(rid, []).append(f"{key[0]} {key[1]}")
    changes = [{"role": r, "path": p, "old": o, "new": n, "runs": rids} for (r, p, o, n), rids in grouped.items()]
    return sorted(changes, key=lambda c: (c["role"], c["path"])), per_run


def _cause(ra: Row, rb: Row, changed_files: list[str] | None) -> str:
    code = (ra.software_version, ra.code_hash) != (rb.software_version, rb.code_hash)
    if changed_files and code:
        return "input files and software changed"
    if changed_files:
        return "input files changed: " + ", ".join(changed_files)
    if code:
        return (f"software changed: {ra.software_version} ({ra.code_hash[:12]}) -> "
                f"{rb.software_version} ({rb.code_hash[:12]})")
    return "neither the input files nor the software changed"


def _verdicts(a: BatchSide, b: BatchSide) -> tuple[list, list, list]:
    """New failures (failing in B, not in A or not failing there), fixed, still failing."""
    new = []
    for rid, r in b.runs.items():
        old = a.runs[rid].verdict if rid in a.runs else None
        if r.verdict in FAILING and old not in FAILING:
            new.append((rid, old, r))
    both = [rid for rid in b.runs if rid in a.runs]
    fixed = [(rid, a.runs[rid], b.runs[rid]) for rid in both
             if a.runs[rid].verdict in FAILING and b.runs[rid].verdict == "passed"]
    still = [rid for rid in both if a.runs[rid].verdict in FAILING and b.runs[rid].verdict in FAILING]
    return new, fixed, still


def _drifts(a: BatchSide, b: BatchSide) -> dict[str, list[dict]]:
    """The figures of the runs both judged that moved beyond B's tolerances: a baseline's comparison."""
    judged = [rid for rid in b.runs if rid in a.runs and a.runs[rid].verdict in JUDGED
              and b.runs[rid].verdict in JUDGED]
    return baseline.compare({rid: a.figures[rid] for rid in judged}, {rid: b.figures[rid] for rid in judged},
                            _tolerance(b.batch))["drifts"]


def diff(conn: Connection, batch_a: Row, batch_b: Row) -> Diff:
    a, b = _side(conn, batch_a), _side(conn, batch_b)
    common = [rid for rid in b.runs if rid in a.runs]
    new_failures, fixed, still = _verdicts(a, b)
    drifts = _drifts(a, b)
    changes, per_run = _input_changes(a, b, common)
    explained = list(drifts) + [rid for rid, old, _ in new_failures if old is not None]
    causes = {rid: _cause(a.runs[rid], b.runs[rid], per_run.get(rid)) for rid in explained}
    pks = [b.runs[rid].id for rid in drifts]
    units = {f.name: f.unit for f in conn.execute(select(t.figures.c.name, t.figures.c.unit)
                                                   .where(t.figures.c.run_pk.in_(pks)))} if pks else {}
    return Diff(batch_a, batch_b, new_failures, fixed, still, [rid for rid in b.runs if rid not in a.runs],
                [rid for rid in a.runs if rid not in b.runs], drifts, changes, causes, units)
