"""The driver robot on the virtual bench: trace following, stops, shifts and the dyno's braking."""

from __future__ import annotations

import pytest

from maneuver.params.vehicle import load_vehicle
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

from conftest import ROOT, plan_from_text

def _single_axle(v) -> bool:
    return v.physical is None or v.physical.driven_axle != "both"


# vehicles the robot can drive on the single-axle bench (all-wheel drive needs a 4x4: test_four_wheels)
DRIVABLE = [p for p in sorted((ROOT / "vehicles").glob("*.toml")) if load_vehicle(p).drivable
            and _single_axle(load_vehicle(p))]


# every vehicle the robot can drive, each on a bench it stands on: all-wheel drive on the 4x4,
# whose per-wheel road is simulated in physical form
ON_ITS_BENCH = {p: ("" if _single_axle(load_vehicle(p)) else "road load physical\nbench awd_4x4\n")
                for p in sorted((ROOT / "vehicles").glob("*.toml")) if load_vehicle(p).drivable}


def drive(tmp_path, vehicle, body, noise=True, out=None, header=""):
    plan = plan_from_text(header + "step s:\n" + body, tmp_path, vehicle=vehicle)
    return run_plan(plan, out, RunOptions(noise=noise))


def test_there_are_three_drivable_vehicles():
    assert {p.stem for p in DRIVABLE} == {"compact_1l0_mt", "compact_1l0_at", "ev_compact"}


def test_every_drivable_vehicle_drives_the_cycles():
    assert set(ON_ITS_BENCH) == set(DRIVABLE) | {ROOT / "vehicles" / "awd_suv_ev.toml"}


@pytest.mark.parametrize("cycle", ["HWFET", "UDDS", "WLTC3b"])
@pytest.mark.parametrize("vehicle", sorted(ON_ITS_BENCH), ids=lambda p: p.stem)
def test_robot_drives_the_cycle_inside_the_epa_window(tmp_path, vehicle, cycle):
    """The AWD SUV drives on the 4x4 bench at about 110x real time: its three cycles cost about 36 s."""
    res = drive(tmp_path, vehicle, f"    shift auto\n    drive cycle {cycle}\n"
                                   "    check trace within epa window\n    check rmsse < 0.8 km/h\n",
                header=ON_ITS_BENCH[vehicle])
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]
    table = res.steps[0].traces[0]
    assert table["complete"] and table["windows"]["epa"]["violations"] == 0
    assert table["j2951"]["rmsse_kmh"] < 0.8


def test_trace_checks_fail_when_the_car_cannot_follow(tmp_path):
    """US06 needs more power than the 1.0 L has: RMSSE and IWR show it (slow at full power is
    excused by the EPA window, not by the J2951 indices). `check` refuses the shipped US06 on this
    car (docs/language.md, "Foresight"); its trace as a user's file is not foreseen, and runs."""
    us06 = ROOT / "src" / "maneuver" / "cycles" / "us06.csv"
    res = drive(tmp_path, ROOT / "vehicles" / "compact_1l0_mt.toml",
                f'    shift auto\n    drive cycle "{us06}"\n    check rmsse < 0.8 km/h\n    check iwr between -2 % and 4 %\n')
    assert res.verdict == "failed"
    failed = {c.name for c in res.steps[0].criteria if c.verdict == "failed"}
    assert failed == {"check rmsse < 0.8 km/h", "check iwr between -2 % and 4 %"}


def test_manual_stops_with_the_clutch_open_and_idles_in_neutral(tmp_path):
    res = drive(tmp_path, ROOT / "vehicles" / "compact_1l0_mt.toml", "    shift auto\n    drive cycle UDDS phase transient\n",
                out=tmp_path / "o")
    assert res.verdict == "passed"
    rows = [r.split(",") for r in (tmp_path / "o" / "recording.csv").read_text().splitlines()[1:]]
    stopped = [r for r in rows if float(r[1]) < 0.05 and float(r[7]) == 0.0]
    assert stopped, "the car stands still during the trace's idle phases"
    for r in stopped:
        assert r[6] == "0", "standing still in neutral"
        assert abs(float(r[11]) - 850.0) < 30.0, "the engine idles"


def test_decelerate_with_dyno_never_touches_the_brake(tmp_path):
    res = drive(tmp_path, ROOT / "vehicles" / "compact_1l0_mt.toml",
                "    shift auto\n    decelerate with dyno\n    drive cycle HWFET\n"
                "    check max brake < 0.1 %\n    check trace within epa window\n")
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]


def test_drive_cycle_with_its_own_gear_table(tmp_path):
    trace = tmp_path / "gears.csv"
    rows = ["time_s,speed_kmh,gear"] + [f"{t},{min(t * 3.0, 45.0)},{1 if t < 5 else 2 if t < 12 else 3}"
                                         for t in range(0, 40)]
    trace.write_text("\n".join(rows) + "\n")
    res = drive(tmp_path, ROOT / "vehicles" / "compact_1l0_mt.toml",
                f'    shift auto\n    drive cycle "{trace}"\n    check max gear <= 3\n    check max gear >= 3\n',
                out=tmp_path / "o")
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]
    gears = {int(r.split(",")[6]) for r in (tmp_path / "o" / "recording.csv").read_text().splitlines()[1:]}
    assert gears <= {0, 1, 2, 3} and 3 in gears
