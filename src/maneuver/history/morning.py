"""What the morning index (regress/index.py) shows from the results database: for one recorded
batch, the night before (its verdict per run, what changed under each run, the drifts since) and the
trends of the key figures over the recorded nights of the same batch name (docs/regression.md)."""

from __future__ import annotations

from sqlalchemy import or_, select
from sqlalchemy.engine import Connection

from maneuver.history import query as q
from maneuver.history import schema as t

FAILING = ("failed", "aborted", "error")
#: the key figures whose trend the page draws (regress/figures.py's names)
TREND_PATTERNS = ("%/statistics/f0_N/mean", "%/statistics/f1_N_per_kmh/mean", "%/statistics/f2_N_per_kmh2/mean",
                  "%/coastdown1/fit/f0_N", "%/trace%/rmsse_kmh", "%/trace%/epa_violations", "%/shifts/shift_time_s/mean")
MAX_TRENDS = 60


def _earlier(conn: Connection, this) -> list:
    """The batches of the same name before this one, newest first."""
    b = t.batches.c
    before = or_(b.started < this.started, (b.started == this.started) & (b.id < this.id))
    return list(conn.execute(select(t.batches).where(b.name == this.name, b.id != this.id, before)
                             .order_by(b.started.desc(), b.id.desc())))


def _changed_inputs(d: q.Diff) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for c in d.input_changes:
        old, new = (c[k][:12] if c[k] and c[k] != "absent" else c[k] or "unreadable" for k in ("old", "new"))
        for rid in c["runs"]:
            out.setdefault(rid, []).append(f"{c['role']} {c['path']} (sha256 {old} -> {new})")
    return out


def _failing_nights(conn: Connection, earlier: list, run_ids: list[str]) -> dict[str, int]:
    """How many nights before this one each run has been failing without a break."""
    if not earlier:
        return {}
    order = {b.id: i for i, b in enumerate(earlier)}
    seen: dict[str, dict[int, str]] = {}
    for r in conn.execute(select(t.runs.c.run_id, t.runs.c.batch_id, t.runs.c.verdict)
                          .where(t.runs.c.batch_id.in_(list(order)), t.runs.c.run_id.in_(run_ids))):
        seen.setdefault(r.run_id, {})[order[r.batch_id]] = r.verdict
    out = {}
    for rid, by_night in seen.items():
        n = 0
        while by_night.get(n) in FAILING:
            n += 1
        out[rid] = n
    return out


def _trends(conn: Connection, batches: list, first_ids: list[str]) -> list[dict]:
    """Series (run, figure, [[time stamp, value], ...] oldest first) of the key figures."""
    stamps = {b.id: q.stamp(b.started) for b in batches}
    runs = {r.id: (r.run_id, r.batch_id) for r in conn.execute(
        select(t.runs.c.id, t.runs.c.run_id, t.runs.c.batch_id).where(t.runs.c.batch_id.in_(list(stamps))))}
    if not runs:
        return []
    f = t.figures.c
    series: dict[tuple[str, str], list] = {}
    rows = conn.execute(select(f.run_pk, f.name, f.value).where(f.run_pk.in_(list(runs)), f.value.is_not(None),
                                                                or_(*(f.name.like(p) for p in TREND_PATTERNS))))
    position = {b.id: i for i, b in enumerate(batches)}
    for r in rows:
        rid, batch_id = runs[r.run_pk]
        series.setdefault((rid, r.name), []).append((position[batch_id], stamps[batch_id], r.value))
    first = {rid: i for i, rid in enumerate(first_ids)}
    keys = sorted(series, key=lambda k: (first.get(k[0], len(first)), q._natural(k[0]), q._natural(k[1])))
    return [{"run": rid, "figure": name, "points": [[s, v] for _, s, v in sorted(series[(rid, name)])]}
            for rid, name in keys[:MAX_TRENDS]]


def morning(conn: Connection, batch_pk: int, nights: int = 30) -> dict:
    """The history the morning index shows for batch `batch_pk` (plain data: regress/index.py)."""
    this = conn.execute(select(t.batches).where(t.batches.c.id == batch_pk)).one()
    earlier = _earlier(conn, this)[: max(0, nights - 1)]
    mine = q.batch_runs(conn, this.id)
    out: dict = {"nights": len(earlier) + 1, "first": q.stamp((earlier[-1] if earlier else this).started),
                 "last": q.stamp(this.started), "previous": None, "runs": {}, "drifts": {}}
    prev_runs: dict = {}
    changed: dict[str, list[str]] = {}
    causes: dict[str, str] = {}
    if earlier:
        d = q.diff(conn, earlier[0], this)
        out["previous"] = {"batch": earlier[0].id, "started": q.stamp(earlier[0].started)}
        out["drifts"] = d.drifts
        prev_runs = {r.run_id: r.verdict for r in q.batch_runs(conn, earlier[0].id)}
        changed, causes = _changed_inputs(d), d.run_causes
    streak = _failing_nights(conn, earlier, [r.run_id for r in mine if r.verdict in FAILING])
    for r in mine:
        n = streak.get(r.run_id, 0)
        out["runs"][r.run_id] = {"previous_verdict": prev_runs.get(r.run_id), "changed_inputs": changed.get(r.run_id, []),
                                 "cause": causes.get(r.run_id),
                                 "since": f"failing {n + 1} nights" if n and r.verdict in FAILING else None}
    attention = [r.run_id for r in mine if r.verdict in FAILING or r.run_id in out["drifts"]]
    out["trends"] = [s for s in _trends(conn, list(reversed(earlier)) + [this], attention) if len(s["points"]) >= 2]
    return out
