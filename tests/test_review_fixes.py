"""Behaviour a demanding engineer checks for: no creep at a stop, no torque from a stalled engine,
shift metrics independent of the step, and a checker that refuses what cannot work."""

from __future__ import annotations

import numpy as np
import pytest

from maneuver.analysis import trace as tr
from maneuver.errors import SourceErrors
from maneuver.params.vehicle import load_vehicle
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
from maneuver.sim.powertrain import EngineMap

from conftest import ROOT, plan_from_text

MT = ROOT / "vehicles" / "compact_1l0_mt.toml"
AT = ROOT / "vehicles" / "compact_1l0_at.toml"


def run_text(tmp_path, text, vehicle, out=None, **kw):
    return run_plan(plan_from_text(text, tmp_path, vehicle=vehicle, **kw), out, RunOptions(noise=False))


def test_automatic_stands_still_on_the_brake_during_idle_phases(tmp_path):
    res = run_text(tmp_path, "step s:\n    shift auto\n    drive cycle UDDS phase transient\n", AT, out=tmp_path / "o")
    assert res.verdict == "passed"
    rows = np.array([[float(x) for x in r.split(",")] for r in
                     (tmp_path / "o" / "recording.csv").read_text().splitlines()[1:]])
    t, speed, target = rows[:, 0], rows[:, 1], rows[:, 7]
    # well inside each idle phase (target 0 for the last 2 s and the next 2 s) the car stands still
    idle = np.array([np.all(target[max(0, i - 20):i + 20] == 0.0) for i in range(len(t))])
    assert idle.sum() > 100
    assert speed[idle].max() < 0.05, "no creep through the torque converter"


def test_engine_gives_no_torque_at_standstill():
    e = EngineMap(load_vehicle(MT).powertrain.engine)
    assert e.torque(0.0, 1.0) <= 0.0
    assert e.torque(0.25 * e.idle_w, 1.0) < e.curves(0.25 * e.idle_w)[0]


def test_shift_metrics_do_not_depend_on_the_step(tmp_path):
    text = ("step s:\n    shift auto\n    accelerate to 40 km/h\n    repeat 3:\n"
            "        shift from 2 to 3 at 40 km/h pedal 60 %\n")
    fine = run_text(tmp_path, text, MT, timestep_s=0.001).steps[0].shifts["statistics"]
    base = run_text(tmp_path, text, MT).steps[0].shifts["statistics"]
    assert fine["shift_time_s"]["mean"] == pytest.approx(base["shift_time_s"]["mean"], rel=0.05)
    assert fine["peak_jerk_mps3"]["mean"] == pytest.approx(base["peak_jerk_mps3"]["mean"], rel=0.2)


def test_epa_excuse_needs_full_power_all_along():
    t = np.arange(0, 60, 0.1)
    target = np.full_like(t, 60 / 3.6)
    driven = target.copy()
    slow = (t >= 10) & (t < 20)
    driven[slow] -= 3 * 0.44704 + 2 * 0.44704
    sometimes = slow & (np.arange(len(t)) % 15 == 0)
    assert len(tr.epa_window(t, target, driven, full_pedal=sometimes)) == 1
    assert tr.epa_window(t, target, driven, full_pedal=slow) == []


def _check_error(tmp_path, text, vehicle=MT, **kw) -> str:
    with pytest.raises(SourceErrors) as e:
        plan_from_text(text, tmp_path, vehicle=vehicle, **kw)
    return e.value.render()


def test_checker_rejects_a_step_too_long_for_the_speed_controller(tmp_path):
    msg = _check_error(tmp_path, "timestep 50 ms\nphysics step 50 ms\nstep s:\n    hold 50 km/h for 10 s\n")
    assert "seq.mnv:2:14: error: a physics step of 50 ms is too long for the bench's speed controller" in msg
    # by default the physics step is 1 ms (or the timestep's whole fraction below it): no error
    assert plan_from_text("timestep 50 ms\nstep s:\n    hold 50 km/h for 1 s\n", tmp_path,
                          vehicle=MT).physics_step_s == pytest.approx(0.001)


def test_checker_rejects_a_coastdown_in_gear(tmp_path):
    msg = _check_error(tmp_path, "step s:\n    shift auto\n    accelerate to 110 km/h\n"
                                 "    coastdown from 100 km/h to 30 km/h\n")
    assert "seq.mnv:4:5: error: a coastdown is made in neutral, but the car is in gear here" in msg


def test_checker_rejects_a_shift_that_would_over_rev(tmp_path):
    msg = _check_error(tmp_path, "step s:\n    shift auto\n    shift from 3 to 2 at 100 km/h pedal 50 %\n")
    assert "at 100 km/h in gear 2 the engine would turn at" in msg and "outside 850..6500 rpm" in msg


@pytest.mark.parametrize("at, message", [
    ("7000 rpm", "seq.mnv:3:26: error: the engine cannot run at 7000 rpm: it turns between 850 and 6500 rpm"),
    ("600 rpm", "seq.mnv:3:26: error: the engine cannot run at 600 rpm: it turns between 850 and 6500 rpm"),
    ("5 kg", "seq.mnv:3:26: error: the shift point must be a speed (km/h, mph, m/s) or an engine speed (rpm), "
             "got 5 kg (a mass)"),
])
def test_checker_rejects_an_engine_speed_the_car_cannot_run_at(tmp_path, at, message):
    msg = _check_error(tmp_path, f"step s:\n    shift auto\n    shift from 2 to 3 at {at} pedal 60 %\n")
    assert message in msg


def test_checker_rejects_an_engine_speed_that_over_revs_the_next_gear(tmp_path):
    """6000 rpm in 3rd is a speed at which 2nd would turn the engine above max_rpm (DRV-4, PT-2)."""
    from maneuver.sim.powertrain import engine_rpm_at, road_speed_at

    pt, r = load_vehicle(MT).powertrain, load_vehicle(MT).wheels.radius_m
    v = road_speed_at(6000.0, pt, 3, r)
    msg = _check_error(tmp_path, "step s:\n    shift auto\n    shift from 3 to 2 at 6000 rpm pedal 50 %\n")
    assert (f"at {v * 3.6:.4g} km/h (6000 rpm in gear 3) in gear 2 the engine would turn at "
            f"{engine_rpm_at(v, pt, 2, r):.0f} rpm, outside 850..6500 rpm") in msg


def test_shift_manoeuvre_set_by_engine_speed_starts_there(tmp_path):
    """`at 3000 rpm` brings the car to the speed at which 2nd turns the engine at 3000 rpm and holds
    it there: the engine speed when the pedal goes down is 3000 rpm within what the approach's
    0.3 km/h band allows in 2nd."""
    from maneuver.sim.powertrain import engine_rpm_at, road_speed_at

    veh = load_vehicle(MT)
    pt, r = veh.powertrain, veh.wheels.radius_m
    text = "step s:\n    shift auto\n    accelerate to 30 km/h\n    repeat 2:\n        shift from 2 to 3 at 3000 rpm pedal 60 %\n"
    shifts = run_text(tmp_path, text, MT).steps[0].shifts
    assert shifts["complete"] == 2
    band_rpm = engine_rpm_at(0.3 / 3.6, pt, 2, r)
    for s in shifts["list"]:
        assert s["engine_rpm_start"] == pytest.approx(3000.0, abs=band_rpm)
        assert s["speed_start_kmh"] == pytest.approx(road_speed_at(3000.0, pt, 2, r) * 3.6, abs=0.3)
        assert s["engine_rpm_before"] > s["engine_rpm_start"]  # the 0.5 s of pedal before the request
        assert s["engine_rpm_after"] < s["engine_rpm_before"]  # an upshift


def test_checker_rejects_a_trace_gear_the_car_lacks(tmp_path):
    trace = tmp_path / "g.csv"
    trace.write_text("time_s,speed_kmh,gear\n0,0,0\n10,20,7\n")
    msg = _check_error(tmp_path, f'step s:\n    shift auto\n    drive cycle "{trace}"\n')
    assert "uses gear(s) 7, but the vehicle has gears 1 to 5" in msg


def test_a_trace_that_never_moves_is_not_evaluated(tmp_path):
    trace = tmp_path / "still.csv"
    trace.write_text("time_s,speed_kmh\n0,0\n20,0\n")
    res = run_text(tmp_path, f'step s:\n    shift auto\n    drive cycle "{trace}"\n    check iwr < 4 %\n', MT)
    assert [c.verdict for c in res.steps[0].criteria] == ["not evaluated"]


def test_bench_motoring_after_driving_releases_the_robot(tmp_path):
    res = run_text(tmp_path, "step s:\n    shift auto\n    accelerate to 60 km/h\n    shift neutral\n"
                             "    hold 80 km/h for 10 s\n    check max brake < 0.1 %\n    check max abs(force) < 1 kN during last 5 s\n",
                   MT)
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]


def test_checker_wants_a_physics_step_that_divides_the_timestep(tmp_path):
    msg = _check_error(tmp_path, "timestep 10 ms\nphysics step 3 ms\nstep s:\n    hold 50 km/h for 1 s\n")
    assert "seq.mnv:2:14: error: the physics step (3 ms) must divide the timestep (10 ms)" in msg
