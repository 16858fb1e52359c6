"""Writing into the results database: a run in one transaction (all its rows or none), a batch as
its row, then one transaction per run, then the mark that it is complete.

Everything is read from the run's own files (result.json, and for a batch batch.json): the
database is an index of what the files say, written after them.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from sqlalchemy import update
from sqlalchemy.engine import Connection, Engine

from maneuver import __version__
from maneuver.history import schema as t
from maneuver.history.inputs import code_hash, run_inputs
from maneuver.regress.figures import key_figures

ENERGY_KEY = "energy"  # result.json's (and each step's) energy by component: {"<component>_J": joules, ...}
_UNITS = (("_N_per_kmh2", "N/(km/h)^2"), ("_N_per_kmh", "N/(km/h)"), ("_N", "N"), ("_pct", "%"),
          ("_kmh", "km/h"), ("_kg", "kg"), ("_s", "s"), ("_mps2", "m/s^2"), ("_mps3", "m/s^3"), ("_m", "m"),
          ("_bar", "bar"), ("_J", "J"))
_CHECK = re.compile(r"^(?P<step>.+)/check(?P<i>\d+)/actual$")


@dataclass(frozen=True)
class RunContext:
    """What result.json does not say about a run: where and when it ran, and its place in a batch."""

    run_id: str
    started: datetime  # UTC
    host: str
    cwd: Path  # the folder the run's relative paths are relative to
    folder: str | None = None  # the run's output folder
    wall_s: float | None = None
    batch_pk: int | None = None


@dataclass(frozen=True)
class BatchContext:
    started: datetime
    host: str
    folder: str
    wall_s: float | None = None
    matrix_path: str | None = None


def _number(x) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        return None
    return float(x)


def figure_unit(name: str, check_units: dict[tuple[str, int], str]) -> str:
    """The unit of a key figure: a criterion's actual has its criterion's; the others carry theirs in
    the name (`f0_N`, `t_s`, `er_pct`); counts and verdicts have none."""
    mt = _CHECK.match(name)
    if mt:
        return check_units.get((mt["step"], int(mt["i"])), "")
    parts = name.split("/")
    for part in reversed(parts[1:] if len(parts) > 1 else parts):  # not the step's name: any word may be one
        for suffix, unit in _UNITS:
            if part.endswith(suffix):
                return unit
    return ""


def energy_components(obj) -> list[tuple[str, float]]:
    """(component, joules) of an `energy` object: its numbers keyed `<component>_J`, directly or under
    `components`; anything else in it (a residual in %, a note) is not a component. Absent: none."""
    if not isinstance(obj, dict):
        return []
    ledgers = [(name, obj[name]) for name in ("plant", "road") if isinstance(obj.get(name), dict)]
    if ledgers:  # result.json's ledgers (docs/physics.md EN-1..EN-4), in kJ: "plant.tractive", ...
        return [(f"{name}.{k[:-3]}", float(v) * 1000.0) for name, led in ledgers for k, v in led.items()
                if k.endswith("_kJ") and _number(v) is not None]
    src = obj["components"] if isinstance(obj.get("components"), dict) else obj
    return [(k[:-2], float(v)) for k, v in src.items() if k.endswith("_J") and _number(v) is not None]


def _described(result: dict, spec: dict) -> dict:
    """What a run was: from result.json, else (a run that wrote none) from its batch spec."""
    seq, veh, bench = (result.get(k) or {} for k in ("sequence", "vehicle", "bench"))
    settings = result.get("settings") or {}
    params = settings.get("variation") or dict(spec.get("variation") or ()) or None
    return {"study": spec.get("study"), "parameters": json.dumps(params, sort_keys=True) if params else None,
            "sequence_name": seq.get("name"), "vehicle_name": veh.get("name"),
            "bench": bench.get("ref") or spec.get("bench"), "bench_name": bench.get("name"),
            "seed": settings.get("seed", spec.get("seed"))}


def _run_row(result: dict | None, ctx: RunContext, record: dict | None, files: list[dict]) -> dict:
    res, rec = result or {}, record or {}
    path_of = {f["role"]: f["path"] for f in files}
    return {
        "batch_id": ctx.batch_pk, "run_id": ctx.run_id, **_described(res, rec.get("spec") or {}),
        "sequence": path_of.get("sequence") or (rec.get("spec") or {}).get("sequence", ""),
        "vehicle": path_of.get("vehicle"),
        # the batch's word on the verdict ('error' for a run that broke after it wrote its result)
        "verdict": rec.get("verdict") or res.get("verdict") or "error",
        "reason": res.get("reason") or rec.get("message") or None,
        "started": ctx.started, "duration_s": _number(res.get("duration_s")), "wall_s": ctx.wall_s,
        "software_version": res.get("maneuver_version") or __version__, "code_hash": code_hash(), "host": ctx.host,
        "folder": ctx.folder,
    }


def _criterion_row(run_pk: int, step_pk: int, i: int, c: dict) -> dict:
    return {"run_pk": run_pk, "step_pk": step_pk, "position": i, "name": c.get("name", ""),
            "kind": c.get("kind", ""), "expected": c.get("expected"),
            "expected_value": _number(c.get("expected_value")),
            "actual": _number(c.get("actual")), "unit": c.get("unit"), "time_s": _number(c.get("time_s")),
            "verdict": c.get("verdict", ""), "message": c.get("message")}


def _write_steps(conn: Connection, run_pk: int, result: dict) -> None:
    crit_rows, energy_rows = [], []
    for i, s in enumerate(result.get("steps") or [], 1):
        step_pk = conn.execute(t.steps.insert().values(
            run_pk=run_pk, position=i, name=s["name"], verdict=s["verdict"], start_s=_number(s.get("start_s")),
            end_s=_number(s.get("end_s")), message=s.get("message"))).inserted_primary_key[0]
        crit_rows += [_criterion_row(run_pk, step_pk, j, c) for j, c in enumerate(s.get("criteria") or [], 1)]
        energy_rows += [{"run_pk": run_pk, "step_pk": step_pk, "component": k, "value_J": v}
                        for k, v in energy_components(s.get(ENERGY_KEY))]
    energy_rows += [{"run_pk": run_pk, "step_pk": None, "component": k, "value_J": v}
                    for k, v in energy_components(result.get(ENERGY_KEY))]
    if crit_rows:
        conn.execute(t.criteria.insert(), crit_rows)
    if energy_rows:
        conn.execute(t.energy.insert(), energy_rows)


def _figure_rows(run_pk: int, result: dict) -> list[dict]:
    units = {(s["name"], j): c.get("unit") or "" for s in result.get("steps") or []
             for j, c in enumerate(s.get("criteria") or [], 1)}
    rows = []
    for name, value in key_figures(result).items():
        num = _number(value)
        text = None if num is not None or value is None else str(value)
        unit = figure_unit(name, units) if num is not None else ""
        rows.append({"run_pk": run_pk, "name": name, "value": num, "text": text, "unit": unit})
    return rows


def write_run(engine: Engine, result: dict | None, ctx: RunContext, record: dict | None = None) -> int:
    """One run, in one transaction: its row, steps, criteria, key figures, energy and input files.

    `result` is its result.json (None: the run wrote none: an error, a pair that does not apply);
    `record` its entry of batch.json, if it is a batch's. The input files are hashed before the
    transaction opens, so it holds the database for the inserts only. Returns the run's key."""
    if result is not None:
        files = run_inputs(result, ctx.cwd)
    elif record and record.get("spec"):
        spec = record["spec"]
        stub = {"sequence": {"path": spec["sequence"]}, "bench": {"ref": spec.get("bench")}}
        if spec.get("vehicle"):
            stub["vehicle"] = {"path": spec["vehicle"]}
        files = run_inputs(stub, ctx.cwd)
    else:
        files = []
    files = list({(f["role"], f["path"]): f for f in files}.values())
    row = _run_row(result, ctx, record, files)
    with engine.begin() as conn:
        run_pk = conn.execute(t.runs.insert().values(**row)).inserted_primary_key[0]
        if result is not None:
            _write_steps(conn, run_pk, result)
            figs = _figure_rows(run_pk, result)
            if figs:
                conn.execute(t.figures.insert(), figs)
        if files:
            conn.execute(t.inputs.insert(), [{"run_pk": run_pk, **f} for f in files])
    return run_pk


def _counts(batch: dict) -> dict:
    c = batch.get("counts") or {}
    return {"n_runs": len(batch.get("runs") or []), "n_passed": c.get("passed", 0), "n_failed": c.get("failed", 0),
            "n_aborted": c.get("aborted", 0), "n_error": c.get("error", 0),
            "n_not_applicable": c.get("not applicable", 0)}


def _load(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def begin_batch(engine: Engine, batch: dict, ctx: BatchContext) -> int:
    """The batch's row, marked incomplete until every run is in; returns its number."""
    with engine.begin() as conn:
        return conn.execute(t.batches.insert().values(
            name=batch.get("name", "batch"), started=ctx.started, wall_s=ctx.wall_s, software_version=__version__,
            code_hash=code_hash(), host=ctx.host, verdict=batch.get("verdict", "error"), **_counts(batch),
            matrix_path=ctx.matrix_path, folder=ctx.folder, tolerances=json.dumps(batch.get("tolerances") or {}),
            interrupted=batch.get("interrupted"), complete=False)).inserted_primary_key[0]


def write_batch_runs(engine: Engine, pk: int, batch: dict, out: Path, ctx: BatchContext,
                     walls: dict[str, float] | None = None) -> None:
    """Each run of batch.json in its own transaction, then the mark that the batch is complete. A
    batch stopped while it is recorded keeps the runs recorded so far, each whole, and stays
    marked incomplete."""
    for rec in batch.get("runs") or []:
        folder = out / rec["folder"] if rec.get("folder") else None
        result = _load(folder / "result.json") if folder is not None else None
        write_run(engine, result, RunContext(
            run_id=rec["id"], started=ctx.started, host=ctx.host, cwd=Path.cwd(),
            folder=str(folder.resolve()) if folder is not None else None, wall_s=(walls or {}).get(rec["id"]),
            batch_pk=pk), record=rec)
    with engine.begin() as conn:
        conn.execute(update(t.batches).where(t.batches.c.id == pk).values(complete=True))


def write_batch(engine: Engine, batch: dict, out: Path, ctx: BatchContext,
                walls: dict[str, float] | None = None) -> int:
    """A batch from its batch.json (the content of `out`/batch.json) and its runs' result.json."""
    pk = begin_batch(engine, batch, ctx)
    write_batch_runs(engine, pk, batch, out, ctx, walls)
    return pk
