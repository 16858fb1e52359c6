"""maneuver regress: studies, batches, merged reports, baselines, reruns (docs/regression.md)."""

from __future__ import annotations

import json
import re
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maneuver.cli import main
from maneuver.dsl.parser import parse
from maneuver.errors import SourceError
from maneuver.plan import variation
from maneuver.plan import check_model
from maneuver.params import overrides
from maneuver.params.vehicle import load_vehicle
from maneuver.regress import batch as b
from maneuver.regress.matrix import Matrix, RunGroup, Tolerance, load_matrix

ROOT = Path(__file__).resolve().parent.parent
SEDAN = ROOT / "vehicles" / "sedan_1600.toml"

SHORT = f"""sequence "short coastdown"
vehicle "{SEDAN}"
bench single_roller_2wd
{{header}}
step cd:
    shift neutral
    accelerate to 62 km/h
    coastdown from 60 km/h to 30 km/h in bands of 10 km/h
    check band_time within {{tol}} %
"""


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def short(tmp_path: Path, name: str = "short", header: str = "", tol: float = 10.0) -> Path:
    return write(tmp_path / f"{name}.mnv", SHORT.format(header=header, tol=tol))


def check_error(text: str, tmp_path: Path) -> SourceError:
    seq = parse(text, tmp_path / "s.mnv")
    with pytest.raises(Exception) as e:
        check_model(seq)
    err = e.value
    return err.errors[0] if hasattr(err, "errors") else err


# ---- parameters and studies ------------------------------------------------------------------

def test_parameters_resolve_by_key_or_table_and_key():
    assert overrides.resolve("test_mass_kg") == "mass.test_mass_kg"
    assert overrides.resolve("physical.cd") == "physical.cd"
    with pytest.raises(overrides.OverrideError, match="ambiguous: road_load.f0_N or on_rollers.f0_N"):
        overrides.resolve("f0_N")
    with pytest.raises(overrides.OverrideError) as e:
        overrides.resolve("tset_mass_kg")
    assert e.value.hint == "did you mean 'test_mass_kg'?"
    assert "powertrain.ratios" not in overrides.numeric_parameters()  # a list is not one number


def test_an_override_is_validated_like_the_file():
    sedan = load_vehicle(SEDAN)
    assert overrides.apply(sedan, {"mass.test_mass_kg": 1700.0}).mass.test_mass_kg == 1700.0
    assert sedan.mass.test_mass_kg == 1600.0  # the loaded vehicle is not changed
    with pytest.raises(overrides.OverrideError, match="greater than 100"):
        overrides.apply(sedan, {"mass.test_mass_kg": 50.0})


def test_a_grid_times_samples_with_the_same_draws_at_every_grid_point(tmp_path):
    seq = parse(SHORT.format(tol=10, header="vary tyre_pressure_bar in [2.0, 2.4]\n"
                             "vary test_mass_kg in [1500, 1600, 1700]\n"
                             "sample rotating_mass_kg ~ normal(48, 2) n 4 seed 7"), tmp_path / "s.mnv")
    sets = variation.expand(seq.variations)
    assert len(sets) == 2 * 3 * 4
    draws = np.random.Generator(np.random.PCG64(7)).normal(48, 2, 4)
    for ps in sets:
        assert ps.as_dict()["mass.rotating_mass_kg"] == draws[ps.sample]
    assert [ps.as_dict()["wheels.tyre_pressure_bar"] for ps in sets[:12]] == [2.0] * 12
    assert sets[5].as_dict()["mass.test_mass_kg"] == 1600.0 and sets[5].sample == 1
    assert variation.expand(seq.variations) == sets  # the same seed, the same study


def test_study_errors_point_at_the_line(tmp_path):
    e = check_error(SHORT.format(tol=10, header="vary tset_mass_kg in [1500]"), tmp_path)
    assert (e.span.line, e.span.column, e.message, e.hint) == (4, 6, "unknown vehicle parameter 'tset_mass_kg'",
                                                               "did you mean 'test_mass_kg'?")
    e = check_error(SHORT.format(tol=10, header="sample test_mass_kg ~ normal(300, 100) n 50 seed 1"), tmp_path)
    assert e.span.line == 4 and e.message.startswith("sample ") and "greater than 100" in e.message
    e = check_error(SHORT.format(tol=10, header="sample test_mass_kg ~ normal(1600, 10) n 5 seed 1\n"
                                               "sample cd ~ uniform(0.3, 0.32) n 6 seed 2"), tmp_path)
    assert e.span.line == 5 and "drawn together" in e.message
    e = check_error(SHORT.format(tol=10, header="vary cd in [0.28, 0.3]"), tmp_path)
    assert "acts only on a road load in physical form" in e.message and e.hint == "add the header line: road load physical"
    e = check_error(SHORT.format(tol=10, header="vary test_mass_kg in [1500]\nvary mass.test_mass_kg in [1600]"),
                    tmp_path)
    assert e.span.line == 5 and "varied twice" in e.message


def test_the_language_refuses_a_distribution_it_does_not_know(tmp_path):
    with pytest.raises(SourceError) as e:
        parse(SHORT.format(tol=10, header="sample test_mass_kg ~ normla(1600, 15) n 5 seed 7"), tmp_path / "s.mnv")
    assert e.value.span.line == 4 and e.value.hint == "did you mean 'normal'?"


def test_maneuver_run_sends_a_study_to_regress(tmp_path, capsys):
    path = short(tmp_path, header="vary test_mass_kg in [1500, 1600]")
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "a study of 2 runs" in err and f"maneuver regress {path}" in err


def test_tyre_pressure_scales_the_tyres_rolling_losses():
    """PHY-8: 20 % under the nominal pressure, the tyres roll 0.8^-0.3 = 6.9 % harder; the drive
    line's drag does not change."""
    sedan = load_vehicle(SEDAN)
    low = overrides.apply(sedan, {"wheels.tyre_pressure_bar": 0.8 * 2.3})
    k = 0.8 ** -0.3
    drag = sedan.physical.drive_line_drag_N
    assert low.losses_on_rollers().f0_N == pytest.approx(drag + (sedan.on_rollers.f0_N - drag) * k)
    assert low.losses_on_rollers().f2_N_per_kmh2 == sedan.on_rollers.f2_N_per_kmh2
    assert sedan.losses_on_rollers() == sedan.on_rollers.coefficients()


# ---- batches -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def batch_dir(tmp_path_factory):
    """A batch of a passing and a failing sequence against the sedan and the van, a study, a
    cornering sequence that no single-axle car can do, and a sequence that does not check."""
    d = tmp_path_factory.mktemp("batch")
    short(d, "passing")
    short(d, "failing", tol=0.01)
    short(d, "study", header="sample tyre_pressure_bar ~ uniform(1.9, 2.7) n 6 seed 3")
    write(d / "broken.mnv", "sequence \"broken\"\nstep a:\n    hold 50 kg for 1 s\n")
    write(d / "cornering.mnv", (ROOT / "sequences" / "cornering.mnv").read_text()
          .replace("../vehicles/awd_suv_ev.toml", "awd_suv_ev.toml"))
    shutil.copy(ROOT / "vehicles" / "sedan_1600.toml", d / "sedan.toml")
    shutil.copy(ROOT / "vehicles" / "van_3300.toml", d / "van.toml")
    shutil.copy(ROOT / "vehicles" / "awd_suv_ev.toml", d / "awd_suv_ev.toml")
    write(d / "regress.toml", """name = "test batch"
[[runs]]
sequences = ["passing.mnv", "failing.mnv", "broken.mnv"]
vehicles = ["sedan.toml", "van.toml"]
[[runs]]
sequences = ["study.mnv"]
[[runs]]
sequences = ["cornering.mnv"]
vehicles = ["sedan.toml"]
[tolerances]
"*/fit/*" = { abs = 0.5 }
""")
    # no results database: index.html's trends would tell the batches apart (the same-bytes test below)
    code = main(["regress", str(d / "regress.toml"), "--out", str(d / "out"), "--workers", "2", "--quiet", "--no-db"])
    return d, code


def test_a_batch_runs_every_pair_and_exits_with_the_worst_verdict(batch_dir):
    d, code = batch_dir
    batch = json.loads((d / "out" / "batch.json").read_text())
    verdicts = {r["id"]: r["verdict"] for r in batch["runs"]}
    messages = {r["id"]: r["message"] for r in batch["runs"]}
    assert verdicts["passing__sedan"] == verdicts["passing__van"] == "passed"
    assert verdicts["failing__sedan"] == verdicts["failing__van"] == "failed"
    assert verdicts["broken"] == "error" and "broken.mnv:3:10: error:" in messages["broken"]
    assert verdicts["cornering__sedan"] == "not applicable"
    assert [f"study__{i:04d}" for i in range(6)] == [k for k in verdicts if k.startswith("study")]
    assert code == 2 and batch["verdict"] == "error"  # the broken sequence is the worst
    for r in batch["runs"]:
        if r["verdict"] in ("passed", "failed"):
            assert (d / "out" / r["folder"] / "result.json").is_file()
            assert (d / "out" / r["folder"] / "report.html").is_file()
            assert r["figures"]["cd/verdict"] == r["verdict"]


def test_the_merged_junit_has_one_suite_a_run_and_validates(batch_dir):
    import xmlschema
    from junitparser import JUnitXml

    d, _ = batch_dir
    path = d / "out" / "junit.xml"
    xmlschema.XMLSchema(str(ROOT / "tests" / "data" / "junit.xsd")).validate(str(path))
    suites = {s.name: s for s in JUnitXml.fromfile(str(path))}
    assert suites["cornering__sedan"].skipped == 1  # not applicable: a skipped case with the reason
    assert suites["failing__van"].failures >= 1 and suites["passing__van"].failures == 0
    assert suites["broken"].errors == 1


def test_the_index_links_every_run_report_and_shows_the_study(batch_dir):
    import re

    d, _ = batch_dir
    html = (d / "out" / "index.html").read_text()
    links = [x for x in re.findall(r"href='([^']+)'", html) if not x.startswith("#")]  # not the page's own parts
    assert "runs/passing__sedan/report.html" in links
    assert all((d / "out" / link).is_file() for link in links)
    assert "Study study" in html and html.count("<svg class='hist'") >= 1 and "mean " in html


def test_a_study_histogram_is_an_svg_of_its_bins_with_the_mean_and_escaped_names():
    from maneuver.regress.index import histogram
    from maneuver.regress.outputs import distribution

    d = distribution([1.0, 2.0, 2.0, 3.0, 5.0])
    svg = histogram("parameter/<script>", d)
    assert svg.startswith("<svg class='hist'") and svg.endswith("</svg>") and "<script>" not in svg
    tips = re.findall(r"<title>([-\d.e+]+) to ([-\d.e+]+): (\d+)</title>", svg)
    assert len(tips) == len(d["histogram"]["counts"]) and sum(int(c) for *_, c in tips) == 5
    assert float(tips[0][0]) == 1.0 and float(tips[-1][1]) == 5.0
    assert f"mean {d['mean']:.6g}" in svg
    same = histogram("f0", distribution([7.0, 7.0, 7.0]))  # no spread: one bar of all three
    assert re.findall(r": (\d+)</title>", same) == ["3"] and "nan" not in same
    assert histogram("x", d) == histogram("x", d)  # text, the same bytes each time


def test_a_study_is_summarised_as_distributions(batch_dir):
    d, _ = batch_dir
    batch = json.loads((d / "out" / "batch.json").read_text())
    (study,) = batch["studies"]
    pressures = np.random.Generator(np.random.PCG64(3)).uniform(1.9, 2.7, 6)
    dist = study["figures"]["parameter/wheels.tyre_pressure_bar"]
    assert dist["mean"] == pytest.approx(pressures.mean()) and dist["stdev"] == pytest.approx(pressures.std(ddof=1))
    assert dist["p50"] == pytest.approx(np.median(pressures)) and sum(dist["histogram"]["counts"]) == 6
    # lower pressure, more rolling loss (PHY-8): the fitted f0 falls as the pressure rises
    runs = sorted((r for r in batch["runs"] if r["spec"]["study"]), key=lambda r: r["spec"]["variation"][0][1])
    f0 = [r["figures"]["cd/coastdown1/fit/f0_N"] for r in runs]
    assert f0 == sorted(f0, reverse=True) and f0[0] - f0[-1] > 3.0


def test_a_batch_gives_the_same_bytes_with_one_worker_or_two(batch_dir, tmp_path):
    d, _ = batch_dir
    main(["regress", str(d / "regress.toml"), "--out", str(tmp_path / "one"), "--workers", "1", "--quiet", "--no-db"])
    for name in ("batch.json", "summary.txt", "junit.xml", "index.html"):
        one, two = ((p / name).read_text() for p in (tmp_path / "one", d / "out"))
        if name == "index.html":  # its header names when the batch started, and the host: the rest is the same
            one, two = (re.sub(r"<p class='context'>.*?</p>", "", x) for x in (one, two))
        assert one == two, name
    assert (tmp_path / "one" / "runs" / "study__0003" / "recording.csv").read_bytes() == \
        (d / "out" / "runs" / "study__0003" / "recording.csv").read_bytes()


def test_rerun_failed_runs_only_what_did_not_pass(batch_dir, tmp_path):
    d, _ = batch_dir
    code = main(["regress", "--rerun-failed", str(d / "out"), "--out", str(tmp_path / "again"), "--quiet"])
    again = json.loads((tmp_path / "again" / "batch.json").read_text())
    assert [r["id"] for r in again["runs"]] == ["failing__sedan", "failing__van", "broken"]
    assert code == 2 and again["tolerances"] == {"*/fit/*": {"abs": 0.5, "rel_pct": 0.0}}
    assert main(["regress", "--rerun-failed", str(d / "out"), "--out", str(d / "out"), "--quiet"]) == 2


def test_a_baseline_reports_every_drift_with_old_and_new_values(tmp_path, capsys):
    short(tmp_path, "cd")
    veh = tmp_path / "car.toml"
    shutil.copy(SEDAN, veh)
    args = ["regress", str(tmp_path / "cd.mnv"), "--vehicles", str(veh), "--quiet", "--baseline", str(tmp_path / "base")]
    assert main(args + ["--out", str(tmp_path / "b0")]) == 2  # no baseline yet
    assert "no baseline.json" in capsys.readouterr().err
    assert main(args + ["--out", str(tmp_path / "b1"), "--update-baseline"]) == 0
    assert main(args + ["--out", str(tmp_path / "b2")]) == 0  # the same inputs: no drift
    assert json.loads((tmp_path / "b2" / "batch.json").read_text())["baseline"]["drifts"] == {}
    # the car's own losses grow by 20 N: the bench cannot know, and the coastdown drifts
    veh.write_text(veh.read_text().replace("f0_N = 111.0", "f0_N = 131.0"))
    assert main(args + ["--out", str(tmp_path / "b3")]) == 1
    drifts = json.loads((tmp_path / "b3" / "batch.json").read_text())["baseline"]["drifts"]["cd__car"]
    f0 = next(x for x in drifts if x["figure"] == "cd/coastdown1/fit/f0_N")
    assert f0["new"] - f0["old"] == pytest.approx(20.0, abs=1.0)
    assert f0["change"] == pytest.approx(f0["new"] - f0["old"]) and f0["change_pct"] == pytest.approx(
        100 * (f0["new"] - f0["old"]) / f0["old"])  # absolute and relative
    assert "duration_s" not in {x["figure"] for x in drifts}  # run metadata never drifts (it did change)
    assert "drift cd__car: cd: coastdown 1, band 60-50 km/h, time s [cd/coastdown1/band60-50/t_s]:" in \
        (tmp_path / "b3" / "summary.txt").read_text()
    page = (tmp_path / "b3" / "index.html").read_text()
    attention = page[page.index("id='attention'"):page.index("id='trends'")]
    assert "cd: coastdown 1, fitted f0, N" in attention and f"{f0['change']:+.6g}" in attention
    assert f"{f0['change_pct']:+.3g} %" in attention and "duration" not in attention
    junit = (tmp_path / "b3" / "junit.xml").read_text()
    assert '<testsuite name="baseline"' in junit and "figures drifted" in junit


def test_tolerances_match_figures_by_pattern_in_file_order(tmp_path):
    path = write(tmp_path / "m.toml", """[[runs]]
sequences = ["x.mnv"]
[tolerances]
"*/fit/f0_N" = { abs = 0.5 }
"*/fit/*" = { rel_pct = 1 }
default = { abs = 0.001 }
""")
    m, _ = load_matrix(path)
    from maneuver.regress.matrix import tolerance_for

    assert tolerance_for(m.tolerances, "cd/coastdown1/fit/f0_N") == Tolerance(abs=0.5)
    assert tolerance_for(m.tolerances, "cd/coastdown1/fit/f2_N_per_kmh2").allows(0.03, 0.0302)
    assert not tolerance_for(m.tolerances, "cd/coastdown1/band60-50/t_s").allows(10.0, 10.002)


def test_matrix_errors_have_positions(tmp_path, capsys):
    path = write(tmp_path / "m.toml", '[[runs]]\nsequences = ["x.mnv"]\nvehicels = ["a.toml"]\n')
    assert main(["regress", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:3:12: error: unknown matrix parameter 'runs.0.vehicels'" in err and "did you mean 'vehicles'" in err
    path = write(tmp_path / "m.toml", '[[runs]]\nsequences = ["nothing*.mnv"]\n')
    assert main(["regress", str(path)]) == 2
    assert "no sequence file matches 'nothing*.mnv'" in capsys.readouterr().err


def test_a_matrix_varies_parameters_with_its_own_draws(tmp_path):
    short(tmp_path, "cd")
    write(tmp_path / "m.toml", """[[runs]]
sequences = ["cd.mnv"]
vary = { test_mass_kg = [1550, 1650] }
sample = { n = 3, seed = 11, tyre_pressure_bar = "normal(2.3, 0.1)" }
""")
    m, text = load_matrix(tmp_path / "m.toml")
    plan = b.expand(m, tmp_path, str(tmp_path / "m.toml"), text)
    assert len(plan.specs) == 6 and {s.study for s in plan.specs} == {"cd"}
    draws = np.random.Generator(np.random.PCG64(11)).normal(2.3, 0.1, 3)
    assert [dict(s.variation)["wheels.tyre_pressure_bar"] for s in plan.specs[:3]] == list(draws)


def test_a_local_worker_killed_mid_batch_costs_only_the_run_in_its_hands(tmp_path):
    """A worker process dies (kill -9) after the first run came back: the run it had goes again in a
    fresh worker; every run passes and each has its folder."""
    import multiprocessing
    import signal

    short(tmp_path, "cd", header="vary test_mass_kg in [1500, 1550, 1600, 1650, 1700, 1750]")
    plan = b.expand(Matrix(runs=[RunGroup(sequences=[str(tmp_path / "cd.mnv")])]), tmp_path)
    kills, seen = [], set()

    def kill_one(i, n, rec):
        seen.update(p.pid for p in multiprocessing.active_children() if p.name == "maneuver-worker")
        if not kills:
            victim = next(p for p in multiprocessing.active_children() if p.name == "maneuver-worker")
            os.kill(victim.pid, signal.SIGKILL)
            kills.append(victim.pid)

    batch = b.run_batch(plan, b.BatchOptions(out=tmp_path / "out", workers=2, progress=kill_one))
    assert kills and batch["counts"] == {"passed": 6}
    assert len(seen) >= 3  # the two first workers and the one that took the killed one's place
    assert sorted(p.name for p in (tmp_path / "out" / "runs").iterdir()) == [f"cd__{i:04d}" for i in range(6)]


def test_a_batch_stopped_by_sigterm_keeps_what_finished_and_stops_the_rest_safely(tmp_path):
    """SIGTERM to the batch alone: queued runs are dropped, running ones take their controlled stop
    (their files come back complete), and the merged folder is written."""
    import signal
    import time

    seq = (ROOT / "sequences" / "coastdown.mnv").read_text().replace("../vehicles/", f"{ROOT}/vehicles/")
    write(tmp_path / "long.mnv", seq.replace('bench single_roller_2wd',
                                             'bench single_roller_2wd\nvary test_mass_kg in [1500, 1550, 1600, 1650, '
                                             '1700, 1750, 1800, 1850]'))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "maneuver", "regress", str(tmp_path / "long.mnv"), "--out", str(out),
                             "--workers", "2", "--quiet"], cwd=tmp_path)
    deadline = time.monotonic() + 120
    while not any((out / "runs").glob("*/result.json")) and time.monotonic() < deadline:
        time.sleep(0.05)  # the first run is back: the next two are running
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=120) == 2
    batch = json.loads((out / "batch.json").read_text())
    assert batch["interrupted"] == "interrupted by SIGTERM"
    verdicts = [r["verdict"] for r in batch["runs"]]
    assert verdicts.count("passed") >= 1 and "aborted" in verdicts and len(verdicts) == 8
    stopped = [r for r in batch["runs"] if r["verdict"] == "aborted" and r["folder"]]
    for r in stopped:  # a run stopped mid-way: its own files are complete
        res = json.loads((out / r["folder"] / "result.json").read_text())
        assert res["verdict"] == "aborted" and (out / r["folder"] / "recording.csv").stat().st_size > 0
    assert "the batch was interrupted by SIGTERM" in (out / "summary.txt").read_text()


def test_the_shipped_matrix_checks(tmp_path):
    """regress.toml at the top level is the nightly batch: it expands without errors."""
    m, text = load_matrix(ROOT / "regress.toml")
    plan = b.expand(m, ROOT, str(ROOT / "regress.toml"), text)
    assert not [r for r in plan.decided.values() if r["verdict"] == "error"]
    assert {Path(s.sequence).stem for s in plan.specs} == {p.stem for p in (ROOT / "sequences").glob("*.mnv")}


def test_a_dry_run_checks_every_run_and_runs_nothing(tmp_path, capsys):
    short(tmp_path, "cd", header="sample test_mass_kg ~ normal(1600, 15) n 3 seed 1")
    assert main(["regress", str(tmp_path / "cd.mnv"), "--dry-run", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "cd__0002: ok" in out and "3 runs" in out and not (tmp_path / "o").exists()
    write(tmp_path / "bad.mnv", "sequence \"x\"\nstep a:\n    hold 50 kg for 1 s\n")
    assert main(["regress", str(tmp_path / "bad.mnv"), "--dry-run"]) == 2
    assert "bad: error" in capsys.readouterr().out


def test_the_cli_without_dask_says_how_to_get_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if the extra were not installed
    short(tmp_path, "cd")
    assert main(["regress", str(tmp_path / "cd.mnv"), "--cluster", "tcp://127.0.0.1:1", "--quiet",
                 "--out", str(tmp_path / "o")]) == 2
    assert "pip install 'maneuver[cluster]'" in capsys.readouterr().err
