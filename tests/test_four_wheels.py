"""Four wheels on a 4x4 (and 4x2) bench: load transfer, bends, mu-split, blocked wheels, differentials."""

from __future__ import annotations

import subprocess
import sys
import tomllib

import pytest

from maneuver.errors import SourceErrors
from maneuver.plan import check_sequence
from maneuver.params.vehicle import load_vehicle
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.session import run_plan
from maneuver.sim import wheels as wh
from maneuver.sim.environment import G

from conftest import ROOT, plan_from_text, with_vehicle

SUV = ROOT / "vehicles" / "awd_suv_ev.toml"


def test_longitudinal_and_lateral_load_transfer():
    m, share, h, L, t = 2000.0, 0.5, 0.6, 2.8, 1.6
    fz = wh.normal_loads(m, share, 2.0, 0.0, h, L, t)
    assert sum(fz) == pytest.approx(m * G)
    assert fz[0] + fz[1] == pytest.approx(m * G * share - m * 2.0 * h / L)  # roller-bench thesis §3.1.1
    fz = wh.normal_loads(m, share, 0.0, 3.0, h, L, t)  # a left bend loads the right wheels
    assert fz[1] - fz[0] == pytest.approx(m * 3.0 * h / t)  # per axle: half of the total 2 m a_y h / t


def test_wheel_paths_and_slip():
    v, r, t = 10.0, 50.0, 1.6
    inner, outer, *_ = wh.path_speeds(v, r, True, t)
    assert outer / inner == pytest.approx((r + t / 2) / (r - t / 2))
    assert wh.slip(11.0, 10.0) == pytest.approx(0.1)
    assert wh.slip(0.5, 0.0) == pytest.approx(0.5 / wh.V_MIN_SLIP)


def _run(seq):
    return Runner(check_sequence(ROOT / "sequences" / seq), RunOptions(noise=True)).run()


@pytest.mark.parametrize("step, radius", [(0, 50.0), (1, 20.0)])
def test_cornering_outer_over_inner_is_the_kinematic_ratio(step, radius):
    res = _run("cornering.mnv")
    t = load_vehicle(SUV).physical.track_width_m
    kinematic = (radius + t / 2) / (radius - t / 2)
    ratios = [c.actual for c in res.steps[step].criteria if c.name.startswith("check roller_speed")]
    assert len(ratios) == 2
    for r in ratios:
        assert r == pytest.approx(kinematic, rel=0.005)


def test_mu_split_left_slip_exceeds_right():
    res = _run("mu_split.mnv")
    assert res.verdict == "passed"
    crit = {c.name: c for c in res.steps[1].criteria}
    # a full-throttle start: the robot's pedal reaches its stop (issue 4)
    pedal = crit["check max pedal > 99 % during step"]
    assert (pedal.actual, pedal.unit) == (pytest.approx(100.0, abs=1e-9), "%")
    assert crit["check max slip.front_left - slip.front_right > 0.15 during step"].actual > 0.15
    assert crit["check max slip.front_right < 0.1 during step"].actual < 0.1


# a blocked wheel on its roller (also run over CAN: tests/test_can_brakes.py)
BLOCK = """road load physical
bench {bench}
step s:
    shift auto
    accelerate to 40 km/h
    shift neutral
    set brake rear_left 100 %
    coast until speed < 20 km/h timeout 60 s
    check max roller_speed.rear_left < 0.5 km/h during last 1 s
    check min roller_speed.rear_right > 15 km/h during last 1 s
    check min roller_speed.front_left > 15 km/h during last 1 s
"""


def test_blocked_wheel_stops_its_roller_only(tmp_path):
    res = Runner(plan_from_text(BLOCK.format(bench="awd_4x4"), tmp_path, vehicle=SUV), RunOptions(noise=False)).run()
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]


BEND_LOCKED = """road load physical
bench awd_4x4
step s:
    shift auto
    accelerate to 40 km/h
    set bend 20 m left
    hold 40 km/h for 10 s
    check roller_speed.rear_right / roller_speed.rear_left = 1 within 0.2 % during last 3 s
    check roller_speed.front_right / roller_speed.front_left > 1.05 during last 3 s
"""


def test_locked_differential_makes_an_axle_one(tmp_path):
    suv = load_vehicle(SUV)
    locked = suv.model_copy(update={"physical": suv.physical.model_copy(update={"locked_differentials": ["rear"]})})
    plan = with_vehicle(plan_from_text(BEND_LOCKED, tmp_path, vehicle=SUV), locked)
    res = Runner(plan, RunOptions(noise=False)).run()
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]


def test_a_4x2_bench_refuses_mu_split(tmp_path):
    seq = tmp_path / "mu.mnv"
    seq.write_text((ROOT / "sequences" / "mu_split.mnv").read_text()
                   .replace('"../vehicles/', f'"{ROOT}/vehicles/').replace("bench awd_4x4", "bench awd_4x2"))
    proc = subprocess.run([sys.executable, "-m", "maneuver", "check", str(seq)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "'set surface' needs a bench with independent left and right rollers (a 4x4 bench)" in proc.stderr
    assert "is a 4x2 bench" in proc.stderr and "Traceback" not in proc.stderr


def test_a_4x2_bench_refuses_a_bend(tmp_path):
    """`maneuver check` with `set bend` on the 4x2 bench: exit 2, the reason at the statement."""
    seq = tmp_path / "bend.mnv"
    seq.write_text((ROOT / "sequences" / "cornering.mnv").read_text()
                   .replace('"../vehicles/', f'"{ROOT}/vehicles/').replace("bench awd_4x4", "bench awd_4x2"))
    line = next(i for i, ln in enumerate(seq.read_text().splitlines(), 1) if ln.strip().startswith("set bend"))
    name = tomllib.loads((ROOT / "src" / "maneuver" / "benches" / "awd_4x2.toml").read_text())["name"]
    proc = subprocess.run([sys.executable, "-m", "maneuver", "check", str(seq)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert (f"{seq}:{line}:5: error: 'set bend' needs a bench with independent left and right rollers "
            f"(a 4x4 bench); '{name}' is a 4x2 bench") in proc.stderr
    assert "Traceback" not in proc.stderr


def test_per_wheel_signals_need_a_per_wheel_bench(tmp_path):
    with pytest.raises(SourceErrors) as e:
        plan_from_text("step s:\n    wait 1 s\n    check max slip.front_left < 0.1\n", tmp_path, vehicle=SUV)
    assert "'slip.front_left' is a per-wheel signal: it needs a 4x4 or 4x2 bench" in e.value.render()


@pytest.mark.parametrize("bench", ["awd_4x4", "awd_4x2"])
def test_coastdown_on_a_per_wheel_bench_is_the_physical_road(tmp_path, bench):
    """The car coasts on the 4x4 (and 4x2) as the physical road load says, to 0.5 %."""
    from scipy import integrate

    from maneuver.sim.environment import Environment
    from maneuver.sim.physical_load import PhysicalRoadLoad

    text = (f"road load physical\nbench {bench}\nstep s:\n    shift neutral\n    accelerate to 110 km/h\n"
            "    coastdown from 100 km/h to 20 km/h\n    check band_time within 20 %\n")
    res = Runner(plan_from_text(text, tmp_path, vehicle=SUV), RunOptions(noise=True)).run()
    veh = load_vehicle(SUV)
    roller_r = 0.6096
    load = PhysicalRoadLoad(veh, Environment(), roller_r)
    truth = veh.on_rollers.coefficients()
    for b in res.steps[0].coastdowns[0]["bands"]:
        predicted = integrate.quad(lambda v: veh.effective_mass_kg / (load(v) + truth.force(v)),
                                   b["v_low_kmh"] / 3.6, b["v_high_kmh"] / 3.6)[0]
        assert b["t_measured_s"] == pytest.approx(predicted, rel=0.005), b


PROFILE_RUN = """road load physical
bench awd_4x4
step s:
    shift auto
    accelerate to 30 km/h
    set road profile "bends.csv"
    hold 30 km/h for 40 s
"""


def _recording(out):
    import numpy as np

    lines = (out / "recording.csv").read_text().splitlines()
    cols = lines[0].split(",")
    data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    return {c: data[:, i] for i, c in enumerate(cols)}


def test_road_profile_with_bend_and_surface_columns_on_a_4x4(tmp_path):
    """A profile row of a 40 m left bend plays the kinematic ratio to the rollers; the next row's ice
    is under every wheel: its slip is the one the ice law needs for the tyre force, several times the
    slip dry asphalt would need for the same force."""
    import json

    import numpy as np
    from scipy.optimize import brentq

    from maneuver.sim.tyre import SURFACES

    radius = 40.0
    (tmp_path / "bends.csv").write_text(f"distance_m,bend_radius_m,surface\n0,0,dry_asphalt\n"
                                        f"30,{radius:g},dry_asphalt\n180,0,ice\n")
    out = tmp_path / "o"
    res = run_plan(plan_from_text(PROFILE_RUN, tmp_path, vehicle=SUV), out, RunOptions(noise=False))
    assert res.verdict == "passed"
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert [e["text"] for e in events if e["event"] == "set"] == ['road profile "bends.csv"']
    t_rows = [e["t_s"] for e in events if e["event"] == "road_profile"]
    assert [e["row"] for e in events if e["event"] == "road_profile"] == [0, 1, 2]
    rec = _recording(out)
    t = rec["time_s"]

    in_bend = (t > t_rows[1] + 8.0) & (t < t_rows[2])  # settled in the bend, before the ice
    track = load_vehicle(SUV).physical.track_width_m
    kinematic = (radius + track / 2) / (radius - track / 2)
    for axle in ("front", "rear"):  # a left bend: the right wheels are outside
        ratio = rec[f"roller_speed_{axle}_right_kmh"][in_bend] / rec[f"roller_speed_{axle}_left_kmh"][in_bend]
        assert ratio.mean() == pytest.approx(kinematic, rel=0.005)

    on_ice = (t > t_rows[2] + 8.0) & (t < res.steps[0].end_s)
    assert on_ice.sum() > 50
    slip = rec["slip_front_left_1"][on_ice].mean()
    mu_used = (rec["tyre_force_front_left_N"][on_ice] / rec["normal_load_front_left_N"][on_ice]).mean()
    assert 0.0 < mu_used < SURFACES["ice"].c1
    v = rec["speed_kmh"][on_ice].mean() / 3.6
    fz = rec["normal_load_front_left_N"][on_ice].mean()

    def slip_for(surface):
        return brentq(lambda s: SURFACES[surface].mu(s, v, fz) - mu_used, 0.0, 0.05)

    assert slip == pytest.approx(slip_for("ice"), rel=0.03)
    assert slip > 2.0 * slip_for("dry_asphalt")
    assert abs(np.diff(rec["roller_speed_front_left_kmh"][on_ice])).max() < 0.5  # no spin-up: a steady hold


def test_set_points_of_the_wrong_count_are_refused_not_read_past_their_end():
    """The multi-roller bench and the car index their arrays without checks when compiled: a count
    from outside that does not fit is an error where it comes in."""
    from array import array

    from maneuver.bench.virtual4 import VirtualMultiRollerBench
    from maneuver.params.bench import load_bench, resolve_bench
    from maneuver.params.vehicle import load_vehicle
    from maneuver.sim.car import FourWheelCar

    car = FourWheelCar(load_vehicle(ROOT / "vehicles" / "awd_suv_ev.toml"))
    bench = VirtualMultiRollerBench(load_bench(resolve_bench("awd_4x2")), car, 0.01, physics_dt=0.001)
    with pytest.raises(ValueError, match="2 rollers need 2 set speeds"):
        bench.step_each([5.0], [0.0])
    bench.step_each([5.0, 5.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="four wheels"):
        car.wheel_forces([1.0, 2.0], 0.0, 0.001)
    with pytest.raises(ValueError, match="four wheels"):
        car.wheel_forces_into(array("d", [1.0] * 4), 0.0, 0.001, array("d", [0.0] * 3), array("d", [0.0] * 4))
