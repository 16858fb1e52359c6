"""The results database (src/maneuver/history/): one schema, written and read back on a SQLite file
and on a real PostgreSQL server the tests start themselves (history_backends.py). Writes are atomic
per run: a write that fails, or a writer killed in the middle, leaves no half run.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import signal
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

import pytest
from sqlalchemy import func, select, update
from sqlalchemy.exc import DBAPIError

from history_backends import small_batch
from maneuver import __version__
from maneuver.cli import main
from maneuver.history import query, schema as t
from maneuver.history.inputs import code_hash, input_paths
from maneuver.history.record import BatchContext, RunContext, write_batch, write_run
from maneuver.regress.figures import key_figures

ROOT = Path(__file__).resolve().parent.parent
WHEN = datetime(2025, 6, 1, 2, 0, 0, tzinfo=timezone.utc)


@pytest.fixture(scope="module")
def batch_folder(tmp_path_factory) -> Path:
    """A real batch's folder (two short coastdowns), run once without recording."""
    folder = tmp_path_factory.mktemp("batch")
    matrix = small_batch(folder / "in")
    assert main(["regress", str(matrix), "--out", str(folder / "out"), "--quiet", "--no-db"]) == 0
    return folder / "out"


def _result(batch_folder: Path, run: str = "short__sedan_1600") -> dict:
    return json.loads((batch_folder / "runs" / run / "result.json").read_text(encoding="utf-8"))


def _engine(db_target):
    return t.connect(db_target.url, db_target.display)


def _ctx(run_id: str = "short__sedan_1600") -> RunContext:
    return RunContext(run_id=run_id, started=WHEN, host="bench-pc", cwd=Path.cwd(), folder="/somewhere", wall_s=1.5)


def _counts(engine) -> dict[str, int]:
    with engine.connect() as c:
        return {tab.name: c.execute(select(func.count()).select_from(tab)).scalar()
                for tab in (t.batches, t.runs, t.steps, t.criteria, t.figures, t.energy, t.inputs)}


def test_a_run_reads_back_as_result_json_says(db_target, batch_folder):
    result = _result(batch_folder)
    engine = _engine(db_target)
    pk = write_run(engine, result, _ctx())
    with engine.connect() as c:
        run = c.execute(select(t.runs).where(t.runs.c.id == pk)).one()
        steps = list(c.execute(select(t.steps).where(t.steps.c.run_pk == pk).order_by(t.steps.c.position)))
        crit = list(c.execute(select(t.criteria).where(t.criteria.c.run_pk == pk).order_by(t.criteria.c.position)))
        figs = {f.name: f for f in c.execute(select(t.figures).where(t.figures.c.run_pk == pk))}
        files = {f.role: f for f in c.execute(select(t.inputs).where(t.inputs.c.run_pk == pk))}
    engine.dispose()
    assert (run.run_id, run.verdict, run.batch_id, run.host) == ("short__sedan_1600", result["verdict"], None,
                                                                 "bench-pc")
    assert run.duration_s == result["duration_s"] and run.seed == result["settings"]["seed"]
    assert query.utc(run.started) == WHEN
    assert run.software_version == result["maneuver_version"] and run.code_hash == code_hash()
    assert run.vehicle_name == result["vehicle"]["name"] and run.bench == "single_roller_2wd"
    assert [(s.name, s.verdict, s.start_s, s.end_s) for s in steps] == \
        [(s["name"], s["verdict"], s["start_s"], s["end_s"]) for s in result["steps"]]
    want = [(c["name"], c["kind"], c["expected"], c["actual"], c["unit"], c["verdict"])
            for s in result["steps"] for c in s["criteria"]]
    assert [(c.name, c.kind, c.expected, c.actual, c.unit, c.verdict) for c in crit] == want and want
    # the key figures a baseline compares, bit for bit
    assert {n: (f.value if f.value is not None else f.text) for n, f in figs.items()} == key_figures(result)
    assert figs["cd/coastdown1/fit/f0_N"].unit == "N"
    assert figs["cd/coastdown1/fit/f2_N_per_kmh2"].unit == "N/(km/h)^2"
    assert figs["cd/coastdown1/band60-50/t_s"].unit == "s" and figs["cd/check1/actual"].unit == "%"
    assert figs["verdict"].unit == "" and figs["verdict"].text == result["verdict"]
    # every input file with the hash of its bytes
    assert set(files) == {"sequence", "vehicle", "bench"}
    seq = Path(result["sequence"]["path"])
    assert files["sequence"].path == str(seq)
    assert files["vehicle"].path == str(seq.parent / "sedan_1600.toml")
    assert files["bench"].path.endswith("maneuver/benches/single_roller_2wd.toml")
    for f in files.values():
        data = Path(f.path).read_bytes()
        assert f.sha256 == hashlib.sha256(data).hexdigest() and f.size_bytes == len(data)


def test_the_files_a_sequence_names_are_its_inputs(tmp_path):
    (tmp_path / "seqs").mkdir()
    seq = tmp_path / "seqs" / "s.mnv"
    seq.write_text('sequence "inputs"\nvehicle "../cars/a.toml"\nbench "../benches/b.toml"\n'
                   'calibration "cal.toml"\n\nstep one:\n    drive cycle "trace.csv"\n    drive cycle HWFET\n'
                   '    repeat 2:\n        set road profile "track.csv"\n        change car "../cars/b.toml"\n'
                   '    when speed < 50 km/h then set road profile "other.csv"\n', encoding="utf-8")
    result = {"sequence": {"path": str(seq)}, "vehicle": {"path": str(tmp_path / "seqs/../cars/a.toml")},
              "bench": {"ref": "../benches/b.toml"}, "settings": {"calibration": "cal.toml"}}
    got = input_paths(result, Path("/elsewhere"))
    s = tmp_path / "seqs"
    assert got[:4] == [("sequence", str(seq)), ("vehicle", str(tmp_path / "cars/a.toml")),
                       ("bench", str(tmp_path / "benches/b.toml")), ("calibration", str(s / "cal.toml"))]
    assert got[4] == ("trace", str(s / "trace.csv"))
    assert got[5][0] == "cycle" and got[5][1].endswith("maneuver/cycles/hwfet.csv")
    assert got[6:] == [("road_profile", str(s / "track.csv")), ("change_car", str(tmp_path / "cars/b.toml")),
                       ("road_profile", str(s / "other.csv"))]
    # a bench and a calibration given on the command line are relative to the folder the run started in
    cli = input_paths({**result, "bench": {"ref": "mine.toml"}, "settings": {"calibration": "c2.toml"}}, tmp_path)
    assert ("bench", str(tmp_path / "mine.toml")) in cli and ("calibration", str(tmp_path / "c2.toml")) in cli
    # result.json's own list, when a later schema carries one, is taken as it is
    listed = {"sequence": {"path": str(seq)}, "inputs": [{"role": "vehicle", "path": "x.toml", "sha256": "ab" * 32}]}
    from maneuver.history.inputs import run_inputs

    assert run_inputs(listed, tmp_path) == [{"role": "vehicle", "path": str(tmp_path / "x.toml"),
                                             "sha256": "ab" * 32, "size_bytes": None}]


def test_energy_by_component_is_kept_when_result_json_has_it(db_target, batch_folder):
    measured = _result(batch_folder)  # the ledgers of docs/physics.md EN-1..EN-4, in kJ
    plain = copy.deepcopy(measured)
    plain.pop("energy")
    for s in plain["steps"]:
        s.pop("energy", None)
    with_energy = copy.deepcopy(plain)  # the older form: numbers keyed <component>_J
    with_energy["energy"] = {"aerodynamic_J": 1.25e5, "rolling_J": 8.0e4, "residual_pct": 0.2}
    with_energy["steps"][0]["energy"] = {"components": {"braking_J": 3.5e3, "inertial_J": -1.0e4}}
    engine = _engine(db_target)
    write_run(engine, plain, _ctx())
    assert _counts(engine)["energy"] == 0  # nothing in result.json: nothing to record
    pk = write_run(engine, with_energy, _ctx())
    pk2 = write_run(engine, measured, _ctx())
    with engine.connect() as c:
        rows = {(e.step_pk is None, e.component): e.value_J
                for e in c.execute(select(t.energy).where(t.energy.c.run_pk == pk))}
        ledgers = {(e.step_pk is None, e.component): e.value_J
                   for e in c.execute(select(t.energy).where(t.energy.c.run_pk == pk2))}
    engine.dispose()
    assert rows == {(True, "aerodynamic"): 1.25e5, (True, "rolling"): 8.0e4, (False, "braking"): 3.5e3,
                    (False, "inertial"): -1.0e4}
    run = measured["energy"]
    assert ledgers[(True, "plant.rollers")] == pytest.approx(run["plant"]["rollers_kJ"] * 1000)
    assert ledgers[(True, "road.aerodynamic")] == pytest.approx(run["road"]["aerodynamic_kJ"] * 1000)
    assert (False, "plant.car_on_rollers") in ledgers and (True, "plant.residual") in ledgers
    assert not any(name.endswith("residual_pct") for _, name in ledgers)


def test_a_write_that_fails_inside_its_transaction_leaves_no_half_run(db_target, batch_folder):
    bad = copy.deepcopy(_result(batch_folder))
    bad["steps"][0]["criteria"][-1]["verdict"] = None  # the database refuses it after the run's row and steps
    engine = _engine(db_target)
    with pytest.raises(DBAPIError):
        write_run(engine, bad, _ctx())
    assert set(_counts(engine).values()) == {0}
    write_run(engine, _result(batch_folder), _ctx())  # and the database takes the next run
    counts = _counts(engine)
    engine.dispose()
    assert counts["runs"] == 1 and counts["criteria"] == len(bad["steps"][0]["criteria"])


_KILLED_WRITER = """
import json, sys, time
from datetime import datetime, timezone
from pathlib import Path
from maneuver.history import record
from maneuver.history.schema import connect

url, display, out = sys.argv[1:]
original, calls = record._write_steps, []

def hang_in_the_second_run(conn, run_pk, result):  # the test's probe: the transaction is open here
    original(conn, run_pk, result)
    calls.append(run_pk)
    if len(calls) == 2:
        print("in the second run's transaction", flush=True)
        time.sleep(600)

record._write_steps = hang_in_the_second_run
batch = json.loads(Path(out, "batch.json").read_text())
record.write_batch(connect(url, display), batch, Path(out),
                   record.BatchContext(started=datetime.now(timezone.utc), host="killed", folder=out))
"""


def test_a_writer_killed_mid_run_leaves_no_half_run(db_target, batch_folder):
    engine = _engine(db_target)  # the tables exist before the writer starts
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, db_target.url, db_target.display,
                             str(batch_folder)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "in the second run's transaction"
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    first = _result(batch_folder)
    counts = _counts(engine)
    with engine.connect() as c:
        batch = c.execute(select(t.batches)).one()
        runs = list(c.execute(select(t.runs)))
    assert not batch.complete and [r.run_id for r in runs] == ["short__sedan_1600"]
    assert counts["steps"] == len(first["steps"])
    assert counts["criteria"] == sum(len(s["criteria"]) for s in first["steps"])
    assert counts["figures"] == len(key_figures(first))
    # the database is not left locked: the batch can be recorded again, whole
    write_batch(engine, json.loads((batch_folder / "batch.json").read_text()), batch_folder,
                BatchContext(started=WHEN, host="again", folder=str(batch_folder)))
    with engine.connect() as c:
        assert c.execute(select(func.count()).select_from(t.batches).where(t.batches.c.complete)).scalar() == 1
        assert c.execute(select(func.count()).select_from(t.runs)).scalar() == 3
    engine.dispose()


def test_a_database_of_another_schema_is_refused(db_target):
    engine = _engine(db_target)
    with engine.begin() as c:
        c.execute(update(t.meta).where(t.meta.c.key == "schema").values(value="maneuver.history/0"))
    engine.dispose()
    with pytest.raises(t.HistoryError) as e:
        _engine(db_target)
    assert db_target.display in str(e.value) and "maneuver.history/0" in str(e.value)


def _three_batches(engine, batch_folder) -> None:
    batch = json.loads((batch_folder / "batch.json").read_text())
    for day, name in ((1, "nightly"), (2, "nightly"), (3, "weekly")):
        started = datetime(2025, 6, day, 2, 0, 0, tzinfo=timezone.utc)
        write_batch(engine, {**batch, "name": name}, batch_folder,
                    BatchContext(started=started, host="ci", folder=str(batch_folder)))


@pytest.mark.parametrize("ref, batch", [("1", 1), ("latest", 3), ("latest~1", 2), ("latest~2", 1), ("nightly", 2),
                                        ("nightly~1", 1), ("weekly", 3), ("2025-06-02", 2),
                                        ("2025-06-01T02:00:00Z", 1)])
def test_batches_by_the_names_people_type(db_target, batch_folder, ref, batch):
    engine = _engine(db_target)
    _three_batches(engine, batch_folder)
    with engine.connect() as c:
        assert query.resolve_batch(c, ref).id == batch
    engine.dispose()


def test_a_batch_name_that_names_none_or_many_says_so(db_target, batch_folder):
    engine = _engine(db_target)
    _three_batches(engine, batch_folder)
    with engine.connect() as c:
        for ref, says in (("9", "no batch 9"), ("latest~3", "there are not 4 batches"), ("latest~x", "after ~"),
                          ("2025-06", "names 3 batches"), ("monthly", "no batch 'monthly'")):
            with pytest.raises(t.HistoryError) as e:
                query.resolve_batch(c, ref)
            assert says in str(e.value), (ref, str(e.value))
    engine.dispose()


def test_a_software_change_is_told_from_a_data_change(db_target, batch_folder, tmp_path):
    """The same inputs, figures from another version of maneuver: the diff blames the software."""
    other = tmp_path / "other"
    import shutil

    shutil.copytree(batch_folder, other)
    res = _result(other)
    res["maneuver_version"] = "0.2.0"
    res["steps"][0]["coastdowns"][0]["fit"]["f0_N"] += 1.0
    (other / "runs" / "short__sedan_1600" / "result.json").write_text(json.dumps(res), encoding="utf-8")
    engine = _engine(db_target)
    for folder, day in ((batch_folder, 1), (other, 2)):
        write_batch(engine, json.loads((folder / "batch.json").read_text()), folder,
                    BatchContext(started=datetime(2025, 6, day, tzinfo=timezone.utc), host="ci", folder=str(folder)))
    with engine.connect() as c:
        d = query.diff(c, query.resolve_batch(c, "1"), query.resolve_batch(c, "2"))
    engine.dispose()
    assert [x["figure"] for x in d.drifts["short__sedan_1600"]] == ["cd/coastdown1/fit/f0_N"]
    assert d.input_changes == [] and "short__van_3300" not in d.drifts
    assert d.run_causes["short__sedan_1600"].startswith(f"software changed: {__version__} (")
    assert " -> 0.2.0 (" in d.run_causes["short__sedan_1600"]


def test_a_figure_has_the_unit_its_name_or_criterion_gives():
    from maneuver.history.record import figure_unit

    checks = {("warm_up_s", 2): "km/h"}
    for name, unit in (("duration_s", "s"), ("warm_up_s/verdict", ""), ("warm_up_s/shifts/count", ""),
                       ("warm_up_s/check2/actual", "km/h"), ("cd/statistics/f1_N_per_kmh/mean", "N/(km/h)"),
                       ("hwfet/trace1/rmsse_kmh", "km/h"), ("hwfet/trace1/er_pct", "%"),
                       ("parameter/test_mass_kg", "kg"), ("cd/coastdown2/band125-115/t_s", "s")):
        assert figure_unit(name, checks) == unit, name
