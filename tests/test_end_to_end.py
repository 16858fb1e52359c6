"""maneuver run as a user runs it: a subprocess, its exit code and its output folder."""

from __future__ import annotations

import csv
import json
import statistics
import subprocess
import sys

import pytest

from maneuver.model.signals import RECORDED, RECORDED_ENERGY_PLANT, RECORDED_ENERGY_ROAD

from conftest import ROOT, plan_from_text, run


def maneuver(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "maneuver", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_shipped_coastdown_runs_and_passes(tmp_path):
    out = tmp_path / "out"
    proc = maneuver("run", "sequences/coastdown.mnv", "--out", out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    assert "verdict: passed" in proc.stdout
    result = json.loads((out / "result.json").read_text())
    assert result["verdict"] == "passed"
    assert [s["name"] for s in result["steps"]] == ["warm_up", "coastdowns"]
    cds = result["steps"][1]["coastdowns"]
    assert len(cds) == 3
    for c in cds:
        assert len(c["bands"]) == 11
        assert set(c["bands"][0]) >= {"v_high_kmh", "v_low_kmh", "t_target_s", "t_measured_s", "error_pct",
                                      "tolerance_pct", "verdict"}
        assert set(c["fit"]) >= {"f0_N", "f1_N_per_kmh", "f2_N_per_kmh2"}
    for crit in result["steps"][1]["criteria"]:
        assert set(crit) >= {"expected", "expected_value", "actual", "unit", "time_s", "verdict"}
    stats = result["steps"][1]["statistics"]
    assert stats["coastdowns"] == 3 and stats["fit"]["f2_N_per_kmh2"]["n"] == 3
    # the statistics are those of the per-coastdown fits and band times (stdev with n - 1)
    for key in ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2"):
        per_run = [c["fit"][key] for c in cds]
        assert stats["fit"][key]["mean"] == pytest.approx(statistics.mean(per_run), rel=1e-5, abs=1e-6)
        assert stats["fit"][key]["stdev"] == pytest.approx(statistics.stdev(per_run), rel=1e-4, abs=1e-6)
        assert stats["fit"][key]["stdev"] > 0.0, "three noisy coastdowns do not fit alike"
    for j, band in enumerate(stats["band_times"]):
        per_run = [c["bands"][j]["t_measured_s"] for c in cds]
        assert band["mean_s"] == pytest.approx(statistics.mean(per_run), abs=1e-6)
        assert band["stdev_s"] == pytest.approx(statistics.stdev(per_run), rel=1e-4, abs=1e-6)
    # the recording: 10 Hz, header with units, as long as the run
    with open(out / "recording.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == [col for col, _, _ in RECORDED + RECORDED_ENERGY_PLANT + RECORDED_ENERGY_ROAD]
    assert len(rows) - 1 == result["files"]["recording_rows"]
    assert float(rows[2][0]) - float(rows[1][0]) == pytest.approx(0.1)
    assert float(rows[-1][0]) == pytest.approx(result["duration_s"], abs=0.1)
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert events[0]["event"] == "run_start" and events[-1]["event"] == "run_end"


@pytest.mark.parametrize("vehicle", ["van_3300", "compact_1l0_mt"])
def test_shipped_coastdown_passes_with_every_vehicle(tmp_path, vehicle):
    proc = maneuver("run", "sequences/coastdown.mnv", "--vehicle", f"vehicles/{vehicle}.toml",
                    "--out", tmp_path, "--quiet")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert json.loads((tmp_path / "result.json").read_text())["vehicle"]["path"] == f"vehicles/{vehicle}.toml"


def test_failing_check_exits_1(tmp_path):
    seq = tmp_path / "tight.mnv"
    seq.write_text((ROOT / "sequences" / "coastdown.mnv").read_text()
                   .replace('"../vehicles/', f'"{ROOT}/vehicles/')
                   .replace("check max speed < 135 km/h", "check max speed < 120 km/h"))
    proc = maneuver("run", seq, "--out", tmp_path / "o", "--quiet")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    result = json.loads((tmp_path / "o" / "result.json").read_text())
    crit = next(c for c in result["steps"][1]["criteria"] if c["name"].startswith("check max speed"))
    assert crit["verdict"] == "failed" and crit["unit"] == "km/h" and crit["actual"] > 120
    assert crit["expected"] == "< 120 km/h"


def test_bench_option_overrides_the_sequence_bench(tmp_path):
    """`maneuver run --bench NAME`: the named bench runs the sequence, whatever its header says."""
    import tomllib

    seq = tmp_path / "b.mnv"
    seq.write_text(f'vehicle "{ROOT}/vehicles/sedan_1600.toml"\nbench single_roller_2wd\n'
                   "step s:\n    shift neutral\n    hold 50 km/h for 2 s\n")
    other = "single_roller_2wd_dual_cell"
    proc = maneuver("run", seq, "--bench", other, "--out", tmp_path / "o", "--quiet")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    bench = json.loads((tmp_path / "o" / "result.json").read_text())["bench"]
    shipped = tomllib.loads((ROOT / "src" / "maneuver" / "benches" / f"{other}.toml").read_text())
    assert (bench["ref"], bench["name"]) == (other, shipped["name"])
    proc = maneuver("run", seq, "--bench", "no_such_bench", "--out", tmp_path / "o2", "--quiet")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and "no_such_bench" in proc.stderr


def test_recording_rate_from_the_header(tmp_path):
    """`record at 25 Hz` at the 10 ms default step keeps every 4th step: rows 1/25 s apart."""
    rate_hz = 25.0
    res = run(plan_from_text(f"record at {rate_hz:g} Hz\nstep s:\n    shift neutral\n    hold 30 km/h for 3 s\n",
                             tmp_path), out=tmp_path / "o")
    assert res.verdict == "passed"
    with open(tmp_path / "o" / "recording.csv") as f:
        t = [float(r[0]) for r in list(csv.reader(f))[1:]]
    assert len(t) > 50
    assert all(b - a == pytest.approx(1.0 / rate_hz) for a, b in zip(t, t[1:]))
    assert res.plan.record_hz == rate_hz


def test_force_limit_monitor_stops_the_run_with_exit_2(tmp_path):
    """A force monitor (not only the speed one) aborts: exit 2, result.json and the outputs complete."""
    seq = tmp_path / "force.mnv"
    seq.write_text(f'vehicle "{ROOT}/vehicles/compact_1l0_mt.toml"\nstep up:\n    shift auto\n'
                   "    accelerate to 100 km/h at 3 m/s^2\nstep never:\n    hold 50 km/h for 10 s\n"
                   "monitor:\n    abs(force) < 3 kN else stop\n")  # full pedal in 1st pulls about 4 kN
    out = tmp_path / "o"
    proc = maneuver("run", seq, "--out", out, "--quiet")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    result = json.loads((out / "result.json").read_text())
    assert result["verdict"] == "aborted" and "abs(force) < 3 kN" in result["reason"]
    assert [s["verdict"] for s in result["steps"]] == ["aborted", "skipped"]
    (mon,) = result["monitors"]
    assert mon["triggered"] >= 1 and mon["first_time_s"] is not None
    with open(out / "recording.csv") as f:
        rows = list(csv.reader(f))
    assert len(rows) - 1 == result["files"]["recording_rows"]
    assert float(rows[-1][1]) < 0.5, "the controlled stop brought the rollers to rest"
    assert max(float(r[1]) for r in rows[1:]) < 100.0, "stopped long before the target speed"
    assert float(rows[-1][0]) == pytest.approx(result["duration_s"], abs=0.1)
    events = [json.loads(x)["event"] for x in (out / "events.jsonl").read_text().splitlines()]
    assert "abort" in events and events[-1] == "run_end"


def test_bad_input_exits_2_without_traceback(tmp_path):
    seq = tmp_path / "bad.mnv"
    seq.write_text('sequence "x"\nvehicle "nowhere.toml"\nstep a:\n    hold 50 kg for 10 s\n')
    proc = maneuver("run", seq, "--out", tmp_path / "o")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert f"{seq}:2:9: error: vehicle file not found" in proc.stderr
    assert f"{seq}:4:10: error: the hold speed must be a speed" in proc.stderr
    assert not (tmp_path / "o").exists(), "nothing may move, nor be written, for a sequence that fails its check"


MONITOR_STOP = """
step up:
    accelerate to 120 km/h until time > 1 h
monitor:
    speed < 100 km/h else stop
"""


def test_monitor_stops_the_run_safely_and_outputs_are_complete(tmp_path):
    res = run(plan_from_text(MONITOR_STOP, tmp_path), out=tmp_path / "o")
    assert res.verdict == "aborted"
    assert "speed < 100 km/h" in res.reason
    assert res.steps[0].verdict == "aborted"
    assert res.monitors[0].triggered == 1
    rows = (tmp_path / "o" / "recording.csv").read_text().splitlines()
    last_speed = float(rows[-1].split(",")[1])
    assert last_speed < 0.5, "the controlled stop brings the rollers to rest, recorded"
    assert max(float(r.split(",")[1]) for r in rows[1:]) < 101.0
    events = [json.loads(x)["event"] for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    assert "monitor" in events and "abort" in events and events[-1] == "run_end"


def test_aborted_run_exits_2_and_writes_result(tmp_path):
    seq = tmp_path / "stop.mnv"
    seq.write_text(f'vehicle "{ROOT}/vehicles/sedan_1600.toml"\n' + MONITOR_STOP)
    proc = maneuver("run", seq, "--out", tmp_path / "o", "--quiet")
    assert proc.returncode == 2
    assert json.loads((tmp_path / "o" / "result.json").read_text())["verdict"] == "aborted"


def test_timeout_fails_the_step_and_stops_the_run(tmp_path):
    text = """
step cd:
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h timeout 20 s
step never:
    hold 50 km/h for 10 s
"""
    res = run(plan_from_text(text, tmp_path))
    assert res.verdict == "failed"
    assert res.steps[0].verdict == "failed"
    assert "timeout after 20 s" in res.steps[0].message and "line 4" in res.steps[0].message
    assert res.steps[1].verdict == "skipped"
    cd = res.steps[0].coastdowns[0]
    assert not cd["complete"]
    assert any(b["verdict"] == "missing" for b in cd["bands"])
