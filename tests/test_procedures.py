"""Issue 5: the bench procedures, each run as a user runs it, judged on what the bench measured.

The hidden truths (the rig's parasitic loss, the car's own losses on the rollers) are read here
only to judge the procedures; the procedures themselves never see them.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maneuver.bench.load_cell import LoadCell
from maneuver.errors import SourceErrors
from maneuver.params.lab import Lab
from maneuver.plan import check_sequence
from maneuver.params.bench import LoadCell as LoadCellParams, load_bench
from maneuver.procedures import corrections, statistics
from maneuver.report.result import result_dict
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.session import run_plan
from maneuver.sim.roadload import Coefficients

ROOT = Path(__file__).resolve().parent.parent
SHIPPED_BENCH = ROOT / "src" / "maneuver" / "benches" / "single_roller_2wd.toml"
VEH = ROOT / "vehicles"


def lab_of(folder: Path) -> Lab:
    """The lab of a test whose bench file is in its folder (a sequence names only the lab's benches)."""
    return Lab(benches=(str(folder),))


def run_file(path: Path, out: Path | None = None, noise: bool = True):
    plan = check_sequence(path, lab=lab_of(path.parent))
    return plan, run_plan(plan, out, RunOptions(noise=noise))


def bench_file(tmp_path: Path, name: str = "bench.toml", truth=(26.0, 0.07, 0.0013), cal=(0.0, 0.0, 0.0),
               **replace) -> Path:
    """The shipped bench with another hidden loss and a stale calibration (a bench never calibrated)."""
    text = SHIPPED_BENCH.read_text()
    text = re.sub(r"^\[parasitic_loss\].*?(?=\n\[calibration\])",
                  "[parasitic_loss]\nf0_N = %r\nf1_N_per_kmh = %r\nf2_N_per_kmh2 = %r\n" % truth, text,
                  flags=re.S | re.M)
    text = re.sub(r"^\[calibration\].*", "[calibration]\nf0_N = %r\nf1_N_per_kmh = %r\nf2_N_per_kmh2 = %r\n" % cal,
                  text, flags=re.S | re.M)
    for key, value in replace.items():
        text = re.sub(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
    p = tmp_path / name
    p.write_text(text)
    return p


CALIBRATE = """\
vehicle none
bench "bench.toml"
step mode_1:
    calibrate losses by coastdown from 130 km/h to 10 km/h against 300 N
step mode_2:
    calibrate losses at speeds from 10 km/h to 130 km/h every 10 km/h hold 10 s
"""


def worst_over(c: dict, truth: Coefficients, lo: float = 15.0, hi: float = 130.0) -> float:
    fit = Coefficients(c["f0_N"], c["f1_N_per_kmh"], c["f2_N_per_kmh2"])
    return max(abs(fit.force_at_kmh(v) - truth.force_at_kmh(v)) for v in np.arange(lo, hi + 0.01, 0.5))


# ---- 1. parasitic-loss calibration ----------------------------------------------------------------
def test_calibration_both_modes_recover_the_hidden_loss_within_2_N_with_noise(tmp_path):
    bench_file(tmp_path)
    seq = tmp_path / "cal.mnv"
    seq.write_text(CALIBRATE)
    plan, res = run_file(seq, tmp_path / "out", noise=True)
    assert res.verdict == "passed", res.reason
    truth = Coefficients(26.0, 0.07, 0.0013)
    stale = Coefficients(0.0, 0.0, 0.0)
    for step in res.steps:
        cal = step.procedures["calibration"]
        assert worst_over(cal, truth) < 2.0, (step.name, cal)
        assert worst_over(cal, stale) > 20.0  # it measured something the bench file did not say
    saved = (tmp_path / "out" / "calibration.toml").read_text()
    assert 'bench = "2WD single-axle roller bench, 48 in"' in saved
    assert "mode 2" in saved  # the last calibration of the run is the one written
    assert res.calibration.f0_N == pytest.approx(res.steps[1].procedures["calibration"]["f0_N"])


def test_a_saved_calibration_is_used_by_a_later_run(tmp_path):
    bench_file(tmp_path)
    (tmp_path / "cal.mnv").write_text(CALIBRATE)
    run_file(tmp_path / "cal.mnv", tmp_path / "calrun")
    coast = f'vehicle "{VEH / "sedan_1600.toml"}"\nbench "bench.toml"\n{{cal}}' + """
step cd:
    shift neutral
    accelerate to 130 km/h
    hold 130 km/h for 2 s
    coastdown from 125 km/h to 15 km/h
"""
    (tmp_path / "stale.mnv").write_text(coast.replace("{cal}", ""))
    (tmp_path / "calibrated.mnv").write_text(coast.replace("{cal}", 'calibration "calrun/calibration.toml"\n'))
    _, stale = run_file(tmp_path / "stale.mnv", noise=False)
    plan, good = run_file(tmp_path / "calibrated.mnv", noise=False)
    target = plan.vehicle.road_load.coefficients()
    f0 = lambda r: r.steps[0].coastdowns[0]["fit"]["f0_N"]  # noqa: E731
    # uncalibrated, the road model takes the rig's loss for the car's: the car coasts too far
    assert abs(f0(stale) - target.f0_N) > 15.0
    assert abs(f0(good) - target.f0_N) < 1.0
    assert result_dict(good)["settings"]["calibration"] == "calrun/calibration.toml"


def test_a_calibration_from_another_bench_is_refused_where_it_says_so(tmp_path):
    bench_file(tmp_path)
    (tmp_path / "cal.toml").write_text('bench = "another bench"\n\n[calibration]\nf0_N = 1.0\nf2_N_per_kmh2 = 0.0\n')
    (tmp_path / "s.mnv").write_text(f'vehicle "{VEH / "sedan_1600.toml"}"\nbench "bench.toml"\n'
                                    'calibration "cal.toml"\nstep a:\n    wait 1 s\n')
    with pytest.raises(SourceErrors) as e:
        check_sequence(tmp_path / "s.mnv", lab=lab_of(tmp_path))
    text = str(e.value)
    assert f"{tmp_path / 'cal.toml'}:1:9: error: this calibration was measured on 'another bench'" in text


# ---- 2. road-load setting -------------------------------------------------------------------------
SETTING = """\
vehicle "{veh}"
step setting:
    shift neutral
    set dyno target
    repeat until band_time within tolerance and force_error < 10 N at most 4:
        accelerate to 130 km/h
        hold 130 km/h for 5 s
        coastdown from 125 km/h to 15 km/h in bands of 10 km/h timeout 15 min
        adjust dyno
    check band_time within 5 % above 55 km/h
    check band_time within 10 % at or below 55 km/h
"""


@pytest.mark.parametrize("vehicle", ["sedan_1600", "van_3300"])
def test_road_load_setting_converges_within_4_passes_with_the_car_losses_unknown(tmp_path, vehicle):
    seq = tmp_path / "s.mnv"
    seq.write_text(SETTING.format(veh=VEH / f"{vehicle}.toml"))
    plan, res = run_file(seq, noise=True)
    assert res.verdict == "passed", res.reason
    its = res.steps[0].procedures["iterations"]
    assert 2 <= len(its) <= 4  # the first pass, set to the target, cannot be right: the car loses on the rollers
    assert not its[0]["met"] and its[-1]["met"]
    assert its[0]["dyno_set"]["f0_N"] == pytest.approx(plan.vehicle.road_load.f0_N)
    last = res.steps[0].coastdowns[-1]
    assert all(b["verdict"] == "passed" for b in last["bands"])
    assert its[-1]["force_error_N"] < 10.0 and its[-1]["bands_outside"] == 0
    # the earlier passes are reported, marked as measured on a setting that was then changed
    assert all(c["superseded"] for c in res.steps[0].coastdowns[:-1]) and not last["superseded"]
    # what the setting converged to: the target less the car's hidden losses on the rollers
    truth = plan.vehicle.road_load.coefficients() - plan.vehicle.on_rollers.coefficients()
    assert res.dyno_set.f0_N == pytest.approx(truth.f0_N, abs=3.0)
    assert res.dyno_set.f2_N_per_kmh2 == pytest.approx(truth.f2_N_per_kmh2, abs=3e-4)


def test_the_converged_setting_stays_for_the_following_steps(tmp_path):
    seq = tmp_path / "s.mnv"
    seq.write_text(SETTING.format(veh=VEH / "sedan_1600.toml") + """
step verify:
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h timeout 15 min
    check band_time within 2 %
""")
    _, res = run_file(seq, noise=False)
    assert res.verdict == "passed", res.reason
    assert res.steps[1].criteria[0].actual < 0.5


def test_road_load_setting_beyond_the_machine_force_limit_fails_clearly(tmp_path):
    # a car that drags 600 N on the rollers on a machine of 300 N: the bench would have to push the
    # car harder than it can, so no setting converges
    car = tmp_path / "car.toml"
    car.write_text(re.sub(r"\[on_rollers\]\nf0_N = [\d.]+", "[on_rollers]\nf0_N = 600.0",
                          (VEH / "compact_1l0_mt.toml").read_text()))
    bench_file(tmp_path, truth=(18.0, 0.12, 0.0009), cal=(18.0, 0.12, 0.0009), force_limit_N="300.0")
    seq = tmp_path / "s.mnv"
    seq.write_text('vehicle "car.toml"\nbench "bench.toml"\nstep setting:\n    set dyno target\n'
                   "    repeat until band_time within tolerance at most 3:\n        shift auto\n"
                   "        accelerate to 110 km/h at 0.5 m/s^2\n        shift neutral\n"
                   "        coastdown from 100 km/h to 30 km/h timeout 10 min\n        adjust dyno\n"
                   "step never:\n    wait 1 s\n")
    out = tmp_path / "out"
    _, res = run_file(seq, out)
    assert res.verdict == "failed"
    assert "not met after 3 passes: band_time within tolerance" in res.reason
    assert "force limit" in res.reason
    assert len(res.steps[0].procedures["iterations"]) == 3
    assert res.steps[1].verdict == "skipped"
    assert (out / "events.jsonl").read_text().count('"event": "until"') == 3


# ---- 3. force control ---------------------------------------------------------------------------
def test_rls_and_xil_give_the_same_coastdown(tmp_path):
    _, res = run_file(ROOT / "sequences" / "rls_vs_xil.mnv", noise=True)
    assert res.verdict == "passed", res.reason
    rls, xil = (s.coastdowns[0] for s in res.steps)
    for a, b in zip(rls["bands"], xil["bands"]):
        assert abs(a["error_pct"]) < 0.5 and abs(b["error_pct"]) < 0.5
    assert result_dict(res)["settings"]["control"] == "speed"  # the header's; the steps set their own


def test_force_control_refuses_an_inertia_it_cannot_simulate_stably(tmp_path):
    heavy = tmp_path / "heavy.toml"
    heavy.write_text(re.sub(r"test_mass_kg = [\d.]+", "test_mass_kg = 9000.0", (VEH / "sedan_1600.toml").read_text()))
    seq = tmp_path / "s.mnv"
    seq.write_text('vehicle "heavy.toml"\ncontrol force\nstep a:\n    wait 1 s\n')
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq)
    assert f"{seq}:2:9: error: force control cannot simulate the inertia of" in str(e.value)


def test_beyond_the_stability_limit_force_control_really_fails(tmp_path, monkeypatch):
    # the limit is not a guess: with it lifted, a car of 7.9 times the rollers' mass misses its bands
    import maneuver.plan.context as check

    monkeypatch.setattr(check, "max_inertia_ratio", lambda dt: 100.0)
    heavy = tmp_path / "heavy.toml"
    heavy.write_text(re.sub(r"test_mass_kg = [\d.]+", "test_mass_kg = 10000.0", (VEH / "sedan_1600.toml").read_text()))
    seq = tmp_path / "s.mnv"
    seq.write_text('vehicle "heavy.toml"\ncontrol force\nstep a:\n    shift neutral\n    accelerate to 130 km/h\n'
                   "    hold 130 km/h for 5 s\n    coastdown from 125 km/h to 15 km/h timeout 20 min\n"
                   "    check band_time within 5 %\n")
    _, res = run_file(seq, noise=False)
    assert res.verdict == "failed"


# ---- 4. dual load cell ------------------------------------------------------------------------------
DUAL = LoadCellParams(range_N=5000.0, noise_N=0.5, resolution_N=0.05,
                      high={"range_N": 25000.0, "noise_N": 3.0, "resolution_N": 0.5,
                            "blend_from_N": 3500.0, "blend_to_N": 5000.0})


def test_dual_load_cell_has_no_jump_at_the_hand_over():
    cell = LoadCell(DUAL, np.random.Generator(np.random.PCG64(1)), noise=False)
    forces = np.arange(0.0, 8000.0, 1.0)
    readings = np.array([cell.read(f) for f in forces])
    assert np.max(np.abs(readings - forces)) <= 0.5  # within the coarser cell's resolution
    assert np.max(np.abs(np.diff(readings) - 1.0)) <= 0.55  # no step bigger than a resolution anywhere
    assert cell.weight_high(3000.0) == 0.0 and cell.weight_high(4250.0) == 0.5 and cell.weight_high(6000.0) == 1.0


def test_dual_load_cell_noise_is_each_cells_own():
    cell = LoadCell(DUAL, np.random.Generator(np.random.PCG64(2)), noise=True)
    low = np.array([cell.read(1000.0) for _ in range(20000)])
    high = np.array([cell.read(8000.0) for _ in range(20000)])
    mid = np.array([cell.read(4250.0) for _ in range(20000)])
    assert low.std() == pytest.approx(0.5, rel=0.05)
    assert high.std() == pytest.approx(3.0, rel=0.05)
    assert 0.5 * 3.0 * 0.9 < mid.std() < 3.0  # the blend of both, weighted half and half
    assert abs(low.mean() - 1000.0) < 0.05 and abs(high.mean() - 8000.0) < 0.1


def test_a_dual_cell_whose_hand_over_leaves_the_small_cells_range_is_refused(tmp_path):
    p = bench_file(tmp_path)
    p.write_text(p.read_text().replace("[load_cell]\n", "[load_cell]\nrange_N = 5000.0\n")
                 + "\n[load_cell.high]\nrange_N = 25000.0\nblend_from_N = 3500.0\nblend_to_N = 6000.0\n")
    with pytest.raises(Exception) as e:
        load_bench(p)
    assert "the hand-over must end (6000 N) within the small cell's range (5000 N)" in str(e.value)


def test_the_van_runs_on_the_dual_cell_bench():
    plan, res = run_file(ROOT / "sequences" / "road_load_setting_van.mnv", noise=True)
    assert plan.bench.load_cell.high is not None
    assert res.verdict == "passed", res.reason


# ---- 5. corrections --------------------------------------------------------------------------------
def test_a_coastdown_at_30_degC_and_95_kPa_corrected_equals_the_one_at_reference():
    _, res = run_file(ROOT / "sequences" / "reference_conditions.mnv", noise=True)
    ref = res.steps[0].coastdowns[0]["fit"]
    hot = res.steps[1].coastdowns[0]
    assert hot["ambient"] == {"temperature_degC": pytest.approx(30.0), "pressure_kPa": pytest.approx(95.0)}

    def force(c, v):
        return c["f0_N"] + c["f1_N_per_kmh"] * v + c["f2_N_per_kmh2"] * v * v

    for v in range(20, 121, 10):
        assert force(hot["fit_corrected"], v) == pytest.approx(force(ref, v), rel=0.01)
        assert abs(force(hot["fit"], v) / force(ref, v) - 1.0) > 0.03  # uncorrected, it is not


def test_gtr15_correction_formula_and_reference_sets():
    c = Coefficients(100.0, 0.5, 0.04)
    ref = corrections.REFERENCES["gtr15"]
    out = corrections.to_reference(c, 303.15, 95000.0, ref)
    assert out.f0_N == pytest.approx(100.0 * (1 + 8.6e-3 * 10))
    assert out.f1_N_per_kmh == pytest.approx(0.5 * (1 + 8.6e-3 * 10))
    # K2 = (T / 293 K)(100 kPa / p): GTR 15 prints 293 K, so even at 20 degC and 100 kPa f2 moves 0.05 %
    assert out.f2_N_per_kmh2 == pytest.approx(0.04 * (303.15 / 293.0) * (100.0 / 95.0), rel=1e-12)
    at_ref = corrections.to_reference(c, 293.15, 100000.0, ref)
    assert at_ref.f0_N == 100.0 and at_ref.f2_N_per_kmh2 == pytest.approx(0.04 * 293.15 / 293.0, rel=1e-12)
    same = corrections.to_reference(c, 293.15, 98210.0, corrections.REFERENCES["j2263"])
    assert same == Coefficients(100.0, 0.5, 0.04)
    assert corrections.REFERENCES["nbr10312"].pressure_Pa == 101325.0


def test_f1_absorbed_into_f0_keeps_f2_and_the_mean_force():
    c = Coefficients(100.0, 0.4, 0.04)
    two = corrections.absorb_f1(c, 30.0, 100.0)
    assert two == Coefficients(100.0 + 0.4 * 65.0, 0.0, 0.04)
    v = np.linspace(30.0, 100.0, 701)
    assert np.mean([two.force_at_kmh(x) - c.force_at_kmh(x) for x in v]) == pytest.approx(0.0, abs=1e-9)


def test_two_term_equivalent_is_the_least_squares_f0_f2_over_the_range():
    """COR-4: what a two-term fit of a car with an f1 finds, and what `check f0` judges it against."""
    c = Coefficients(120.0, 0.30, 0.028)
    two = corrections.two_term_equivalent(c, 30.0, 100.0)
    v = np.linspace(30.0, 100.0, 20001)
    f0, f2 = np.linalg.lstsq(np.c_[np.ones_like(v), v * v], c.f0_N + c.f1_N_per_kmh * v + c.f2_N_per_kmh2 * v * v,
                             rcond=None)[0]
    assert (two.f0_N, two.f2_N_per_kmh2) == (pytest.approx(f0, rel=1e-4), pytest.approx(f2, rel=1e-4))
    assert two.f1_N_per_kmh == 0.0 and two.f0_N == pytest.approx(129.0, abs=0.05)
    assert corrections.two_term_equivalent(Coefficients(110.0, 0.0, 0.04), 30.0, 100.0) == \
        Coefficients(110.0, 0.0, 0.04)


def test_a_two_term_fit_of_a_car_with_an_f1_passes_against_the_targets_two_term_form(tmp_path):
    """The electric compact (f1 0.30 N/(km/h)) in the NBR 10312 coastdowns: judged against its
    three-term f0 (120 N) a right fit would be 7 % off; against COR-4's 129.0 N it is within 1 %."""
    text = (ROOT / "sequences" / "nbr10312.mnv").read_text().replace("repeat 10:", "repeat 1:")
    seq = tmp_path / "nbr.mnv"
    seq.write_text(text.replace("../vehicles/compact_1l0_mt.toml", str(ROOT / "vehicles" / "ev_compact.toml")))
    res = Runner(check_sequence(seq), RunOptions(noise=False)).run()
    f0 = next(c for s in res.steps for c in s.criteria if c.name.startswith("check f0"))
    assert f0.verdict == "passed" and f0.expected_value == pytest.approx(129.01, abs=0.01)
    assert abs(f0.actual - f0.expected_value) / f0.expected_value < 0.01


# ---- 6. statistics over repeats -------------------------------------------------------------------------
def test_student_t_is_the_directives_table():
    assert [statistics.student_t(n) for n in range(2, 12)] == [None, None, 3.2, 2.8, 2.6, 2.5, 2.4, 2.3, 2.2, 2.2]


def test_precision_stop_rule_stops_at_the_first_n_that_meets_it():
    _, res = run_file(ROOT / "sequences" / "precision_stop.mnv", noise=True)
    step = res.steps[0]
    times = [[b["t_measured_s"] for b in c["bands"]] for c in step.coastdowns]
    # the precision after each run, recomputed here from the band times the run reported
    p = [max(statistics.precision_pct([t[j] for t in times[:n]]) or np.inf for j in range(len(times[0])))
         if n >= 4 else np.inf for n in range(1, len(times) + 1)]
    first = next(n for n in range(1, 11) if p[n - 1] <= 0.025)
    assert len(times) == first  # stopped there, not later
    assert 4 < first <= 10  # and the limit asked for more than the minimum of four runs
    assert step.statistics["coastdowns"] == first
    assert [it["met"] for it in step.procedures["iterations"]] == [False] * (first - 1) + [True]
    assert step.statistics["precision_pct"] == pytest.approx(p[first - 1], abs=1e-6)


def test_monte_carlo_spread_matches_the_spread_of_the_fits(tmp_path):
    _, res = run_file(ROOT / "sequences" / "nbr10312.mnv", noise=True)
    st = res.steps[1].statistics
    mc = st["monte_carlo"]
    assert mc["samples"] == 10000
    for key in ("f0_N", "f2_N_per_kmh2"):
        assert mc[key]["mean"] == pytest.approx(st["fit"][key]["mean"], rel=2e-3)
        assert 0.3 < mc[key]["stdev"] / st["fit"][key]["stdev"] < 3.0
        assert mc[key]["p2_5"] < mc[key]["mean"] < mc[key]["p97_5"]


# ---- 7. variant prediction: tests/test_variant_prediction.py ----------------------------------------


# ---- the language: errors before anything moves -----------------------------------------------------------
@pytest.mark.parametrize("body, message", [
    ("    repeat until speed < 10 km/h at most 3:\n        coastdown from 125 km/h to 15 km/h\n",
     "a 'repeat until' judges the step's figures; 'speed' is not one"),
    ("    coast until band_time within tolerance\n", "'band_time within tolerance' is judged on coastdowns"),
    ("    calibrate losses at speeds from 10 km/h to 130 km/h every 10 km/h\n",
     "a loss calibration runs on unloaded rollers"),
    ("    set dyno target minus measured\n", "takes the car's losses from a coastdown before it"),
    ("    adjust dyno\n", "'adjust dyno' corrects the setting from a coastdown before it"),
    ("    change car \"nowhere.toml\"\n", "vehicle file not found"),
    ("    set dyno f0 10 N f2 0.01 N/kmh\n", "the dyno's f2 must be a force per speed2"),
    ("    wait 1 s\n    predict variant from step x and step y\n", "no step 'x' before this one"),
    ("    repeat until precision <= 2 % at most 3:\n        wait 1 s\n", "its body needs a coastdown"),
    ("    repeat until precision <= 2 % at most 3:\n        repeat until band_error < 2 % at most 3:\n"
     "            coastdown from 125 km/h to 15 km/h\n", "a 'repeat until' cannot stand inside another one"),
])
def test_procedure_errors_are_located(tmp_path, body, message):
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{VEH / "sedan_1600.toml"}"\nstep a:\n    shift neutral\n    accelerate to 130 km/h\n'
                   + body)
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq)
    assert message in str(e.value)
    assert f"{seq}:" in str(e.value)


@pytest.mark.parametrize("head, body, message", [
    ("vehicle none\n", "    calibrate losses by coastdown from 130 km/h to 115 km/h against 300 N\n",
     "a quadratic loss curve needs at least three bands"),
    ("vehicle none\n", "    calibrate losses by coastdown from 198 km/h to 100 km/h against 300 N\n",
     "mode 1 motors 5 km/h above V1, to 203 km/h exceeds the bench's speed limit"),
    (f'vehicle "{VEH / "sedan_1600.toml"}"\nroad load physical\n', "    set dyno target\n",
     "with 'road load physical' the bench simulates the road from physics"),
    (f'vehicle "{VEH / "sedan_1600.toml"}"\nroad load physical\n', f'    change car "{VEH / "van_3300.toml"}"\n',
     "'change car' keeps the bench's setting, which 'road load physical' does not use"),
])
def test_procedures_that_could_not_do_what_they_say_are_refused(tmp_path, head, body, message):
    seq = tmp_path / "s.mnv"
    seq.write_text(head + "step a:\n" + body)
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq)
    assert message in str(e.value)


@pytest.mark.parametrize("body, where, message", [
    ("    accelerate to 50 km/h\n    check max engine_speed < 3000 rpm\n", "4:15",
     "'engine_speed' is a signal of the car, and with 'vehicle none'"),
    ("    accelerate to 50 km/h\n    coast until speed < 10 km/h\n", "4:5", "with unloaded rollers ('vehicle none')"),
])
def test_unloaded_rollers_only_motor_and_calibrate(tmp_path, body, where, message):
    seq = tmp_path / "s.mnv"
    seq.write_text("vehicle none\nstep a:\n" + body)
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq)
    assert f"{seq}:{where}: error: {message}" in str(e.value)


def test_cli_runs_the_calibration_and_prints_it(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(ROOT / "sequences" / "calibrate_bench.mnv"),
                           "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=300,
                          env={"NO_COLOR": "1", "COLUMNS": "200", "PATH": "/usr/bin:/bin",
                               "XDG_DATA_HOME": os.environ["XDG_DATA_HOME"]})  # the tests' results database
    assert proc.returncode == 0, proc.stderr
    assert "mode_1_constant_force: calibrated loss F_p(v): f0 17.98 N" in proc.stdout
    assert "vehicle: none (unloaded rollers)" in proc.stdout
    assert (tmp_path / "o" / "calibration.toml").is_file()
