"""`maneuver run` and `maneuver regress` record into the results database (--db PATH or URL, the
matrix's db, the default under the data folder, --no-db), never at the cost of a result or an exit
code; and `maneuver history` over three batches of which the middle one ran with a changed vehicle
file: its diff names the file and the drifted figures, and the trend shows the three values.
Both on SQLite and on a real PostgreSQL server (history_backends.py).
"""

from __future__ import annotations

import hashlib
import json
import re
import socket
from pathlib import Path

import pytest
from sqlalchemy import select

from history_backends import small_batch
from maneuver.cli import main
from maneuver.history import schema as t
from maneuver.regress import baseline
from maneuver.regress.matrix import DEFAULT_TOLERANCE


def _run_ids(db: Path | str) -> list[str]:
    from maneuver.history.location import target

    tgt = target(db)
    engine = t.connect(tgt.url, tgt.display)
    with engine.connect() as c:
        ids = [r.run_id for r in c.execute(select(t.runs).order_by(t.runs.c.id))]
    engine.dispose()
    return ids


def test_run_records_into_db_default_or_nothing(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "in"
    small_batch(folder)
    seq = str(folder / "short.mnv")
    db = tmp_path / "mine.sqlite"
    assert main(["run", seq, "--out", str(tmp_path / "a"), "--no-tui", "--db", str(db)]) == 0
    assert f"history: run 1 (short) in {db}" in capsys.readouterr().out
    assert main(["run", seq, "--vehicle", str(folder / "van_3300.toml"), "--out", str(tmp_path / "b"),
                 "--quiet", "--db", str(db)]) == 0
    assert _run_ids(db) == ["short", "short__van_3300"]
    # without --db: the user's data folder; with --no-db: nowhere
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert main(["run", seq, "--out", str(tmp_path / "c"), "--quiet", "--no-db"]) == 0
    assert not (tmp_path / "xdg").exists()
    assert main(["run", seq, "--out", str(tmp_path / "c"), "--quiet"]) == 0
    assert _run_ids(tmp_path / "xdg" / "maneuver" / "results.sqlite") == ["short"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_a_database_that_cannot_be_written_is_a_warning_not_a_failure(tmp_path, capsys, kind):
    folder = tmp_path / "in"
    small_batch(folder)
    seq = folder / "short.mnv"
    seq.write_text(seq.read_text() + "    check max speed < 10 km/h\n", encoding="utf-8")  # a failed run: exit 1
    (tmp_path / "a_file").write_text("not a folder")
    db = str(tmp_path / "a_file" / "x.sqlite") if kind == "sqlite" else \
        f"postgresql://postgres@127.0.0.1:{_free_port()}/nothing_listens"
    out = tmp_path / "out"
    assert main(["run", str(seq), "--out", str(out), "--quiet", "--db", db]) == 1
    err = capsys.readouterr().err
    assert f"warning: results database {db}: the run is not recorded (" in err
    assert f"its files in {out} are complete" in err
    assert json.loads((out / "result.json").read_text())["verdict"] == "failed"


def test_regress_records_into_the_matrix_db_unless_told_otherwise(tmp_path, monkeypatch, capsys):
    matrix = small_batch(tmp_path / "in", db_line='db = "night.sqlite"')
    monkeypatch.chdir(tmp_path)  # the matrix's db is relative to the matrix's folder, not to here
    assert main(["regress", str(matrix), "--out", str(tmp_path / "b1"), "--quiet"]) == 0
    assert _run_ids(tmp_path / "in" / "night.sqlite") == ["short__sedan_1600", "short__van_3300"]
    assert main(["regress", str(matrix), "--out", str(tmp_path / "b2"), "--quiet", "--db", "elsewhere.sqlite"]) == 0
    assert _run_ids(tmp_path / "elsewhere.sqlite") == ["short__sedan_1600", "short__van_3300"]
    assert main(["regress", str(matrix), "--out", str(tmp_path / "b3"), "--no-db"]) == 0
    assert "history:" not in capsys.readouterr().out
    assert len(_run_ids(tmp_path / "in" / "night.sqlite")) == 2


def _history(capsys, db: str, *args: str) -> str:
    capsys.readouterr()
    assert main(["history", *args, "--db", db]) == 0
    return capsys.readouterr().out


def _fit(folder: Path, run: str, key: str) -> float:
    res = json.loads((folder / "runs" / run / "result.json").read_text())
    return res["steps"][0]["coastdowns"][0]["fit"][key]


def _drift_table(text: str) -> set[tuple[str, str]]:
    lines = text.split("drifted figures (")[1].split("\nchanged input files")[0].strip().splitlines()[2:]
    return {tuple(line.split()[:2]) for line in lines}


def test_three_nights_of_which_the_middle_one_changed_a_vehicle(db_target, tmp_path, capsys):
    folder = tmp_path / "in"
    matrix = small_batch(folder)
    car = folder / "sedan_1600.toml"
    original = car.read_text()
    db = db_target.url if db_target.path is None else str(db_target.path)
    hashes, outs = [], []
    for night in range(3):
        # the middle night: the dyno's f2 setting of the sedan changed (0.0284 -> 0.0334 N/(km/h)^2)
        changed = original.replace("set_f2_N_per_kmh2 = 0.0284", "set_f2_N_per_kmh2 = 0.0334")
        assert changed != original
        car.write_text(changed if night == 1 else original)
        hashes.append(hashlib.sha256(car.read_bytes()).hexdigest())
        outs.append(tmp_path / f"night{night + 1}")
        assert main(["regress", str(matrix), "--out", str(outs[-1]), "--quiet", "--db", db]) == 0

    listing = _history(capsys, db, "list")
    assert [line.split()[0] for line in listing.splitlines()[2:5]] == ["3", "2", "1"]

    d12 = _history(capsys, db, "diff", "1", "2")
    vehicle_line = f"  vehicle {car}: sha256 {hashes[0][:16]} -> {hashes[1][:16]}  (runs: short__sedan_1600)"
    assert vehicle_line in d12.splitlines()  # whole on one line, however long: output is never wrapped
    assert "software: the same" in d12
    assert f"short__sedan_1600: input files changed: vehicle {car}" in d12
    # the drifted figures are the baseline comparison's, of the batches' own files
    figs = [{r["id"]: r["figures"] for r in json.loads((o / "batch.json").read_text())["runs"]} for o in outs]
    want = baseline.compare(figs[0], figs[1], lambda name: DEFAULT_TOLERANCE)["drifts"]
    assert set(want) == {"short__sedan_1600"}
    assert _drift_table(d12) == {(rid, x["figure"]) for rid, xs in want.items() for x in xs}
    assert ("short__sedan_1600", "cd/coastdown1/fit/f2_N_per_kmh2") in _drift_table(d12)
    f2 = [_fit(o, "short__sedan_1600", "f2_N_per_kmh2") for o in outs]
    row = next(line for line in d12.splitlines() if "cd/coastdown1/fit/f2_N_per_kmh2" in line)
    assert f"{f2[0]:.6g}" in row and f"{f2[1]:.6g}" in row and f"{(f2[1] - f2[0]) / f2[0] * 100:+.3g} %" in row

    d23 = _history(capsys, db, "diff", "latest~1", "latest")
    assert f"  vehicle {car}: sha256 {hashes[1][:16]} -> {hashes[2][:16]}" in d23
    assert ("short__sedan_1600", "cd/coastdown1/fit/f2_N_per_kmh2") in _drift_table(d23)
    d13 = _history(capsys, db, "diff", "1", "3")
    assert "drifted figures (0 figures" in d13 and "changed input files (0)" in d13

    # the morning index of the middle night: the drifted run first, the changed file beside it
    page = (outs[1] / "index.html").read_text()
    attention = page[page.index("id='attention'"):page.index("id='trends'")]
    assert "short__sedan_1600" in attention and "short__van_3300" not in attention
    assert f"vehicle {car} (sha256 {hashes[0][:12]} -&gt; {hashes[1][:12]})" in attention
    assert "cd: coastdown 1, fitted f2, N/(km/h)^2" in attention
    last = (outs[2] / "index.html").read_text()
    trends = last[last.index("id='trends'"):last.index("id='runs'")]
    assert "3 nights recorded" in trends and trends.count("<svg class='spark'") >= 2  # both runs' f0
    assert "cd: coastdown 1, fitted f0, N" in trends

    png = tmp_path / "f2.png"
    trend = _history(capsys, db, "trend", "short__sedan_1600", "f2_N_per_kmh2", "--png", str(png))
    rows = [line for line in trend.splitlines() if line[:4].isdigit()]
    assert [r.split()[1] for r in rows] == ["1", "2", "3"]
    assert [float(r.split()[-1]) for r in rows] == [float(f"{v:.6g}") for v in f2]
    assert f2[0] == f2[2] != f2[1]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a part of a name matches every figure that has it: each coastdown's fit and the statistics
    many = _history(capsys, db, "trend", "short__van_3300", "f0_N", "--last", "2")
    assert "cd/coastdown1/fit/f0_N" in many and len([x for x in many.splitlines() if x[:4].isdigit()]) == 2


def test_history_says_what_it_cannot_find(tmp_path, capsys):
    assert main(["history", "list", "--db", str(tmp_path / "none.sqlite")]) == 2
    assert "none.sqlite: no results database (nothing has been recorded there yet)" in capsys.readouterr().err
    matrix = small_batch(tmp_path / "in")
    db = str(tmp_path / "r.sqlite")
    assert main(["regress", str(matrix), "--out", str(tmp_path / "b"), "--quiet", "--db", db]) == 0
    for args, says in ((["diff", "1", "7"], "no batch 7"),
                       (["trend", "short__sedan", "f0_N"], "no recorded run 'short__sedan'; recorded runs include: "
                                                          "short__sedan_1600"),
                       (["trend", "short__sedan_1600", "f9_N"], "run 'short__sedan_1600' has no figure 'f9_N'")):
        assert main(["history", *args, "--db", db]) == 2
        assert says in capsys.readouterr().err
    shown = _history(capsys, db, "show", "latest")
    assert "batch 1 'mini'" in shown and "short__van_3300" in shown


def test_a_new_failure_then_fixed_with_the_file_that_broke_it(tmp_path, capsys):
    matrix = small_batch(tmp_path / "in")
    van = tmp_path / "in" / "van_3300.toml"
    good = van.read_text()
    db = str(tmp_path / "r.sqlite")
    broken = re.sub(r"(?m)^test_mass_kg = [0-9.]+", "test_mass_kg = -5.0", good)  # whatever the van's mass
    for night, text in enumerate((good, broken, good)):
        assert text.count("test_mass_kg") and (night != 1 or text != good)
        van.write_text(text)
        want = 2 if night == 1 else 0  # a vehicle file out of range is an error of the batch
        assert main(["regress", str(matrix), "--out", str(tmp_path / f"n{night}"), "--quiet", "--db", db]) == want
    d = _history(capsys, db, "diff", "1", "2")
    assert "new failures (1)\n  short__van_3300: passed -> error: " in d
    assert f"short__van_3300: input files changed: vehicle {van}" in d
    assert "drifted figures (0 figures" in d  # a run that did not run has no figures to compare
    fixed = _history(capsys, db, "diff", "2", "3")
    assert "fixed (1)\n  short__van_3300: error -> passed\n" in fixed
    page = re.sub(r"<[^>]+>", "", (tmp_path / "n2" / "index.html").read_text())  # the morning after the fix
    assert "Fixed since the night before: short__van_3300 (was error)" in page
    broke = (tmp_path / "n1" / "index.html").read_text()
    row = broke[broke.index("id='attention'"):broke.index("id='trends'")]
    assert "short__van_3300" in row and "new</span> (was passed)" in row and f"vehicle {van} (sha256" in row
    shown = _history(capsys, db, "show", "2")
    message = json.loads((tmp_path / "n1" / "batch.json").read_text())["runs"][1]["message"]
    assert "\n" in message.strip() and "".join(f"  {x}\n" for x in message.rstrip().split("\n")) in shown
