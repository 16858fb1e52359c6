"""Powertrains, brakes and the robot's actuators, each against what its equation says."""

from __future__ import annotations

import pytest

from maneuver.driver.actuators import Actuator, GearLever
from maneuver.params.vehicle import load_vehicle
from maneuver.sim.car import CarOnRollers
from maneuver.sim.powertrain import RPM_PER_RAD_S, EngineMap

from conftest import ROOT

MT = load_vehicle(ROOT / "vehicles" / "compact_1l0_mt.toml")
AT = load_vehicle(ROOT / "vehicles" / "compact_1l0_at.toml")
EV = load_vehicle(ROOT / "vehicles" / "ev_compact.toml")
DT = 0.01


def test_engine_map_interpolates_and_governs_idle():
    e = EngineMap(MT.powertrain.engine)
    full, drag = e.curves(3250 / RPM_PER_RAD_S)
    assert full == pytest.approx((95 + 96) / 2, abs=0.05) and drag == pytest.approx(12.5, abs=0.05)
    assert e.torque(3000 / RPM_PER_RAD_S, 0.5) == pytest.approx(0.5 * 95 - 0.5 * 12, abs=0.05)
    assert e.torque(500 / RPM_PER_RAD_S, 0.0) > 0, "below idle the governor adds torque"
    assert e.torque(7000 / RPM_PER_RAD_S, 1.0) < 0, "fuel cut above the maximum speed"


def test_locked_clutch_gives_eq6_force_and_inertia():
    car = CarOnRollers(MT)
    pt = car.pt
    pt.gear, pt.clutch, pt.pedal, pt.locked = 3, 1.0, 1.0, True
    v = 50 / 3.6
    n = MT.powertrain.ratios[2] * MT.powertrain.final_drive
    r = MT.wheels.radius_m
    f, m = car.drive(v, 0.0, DT)
    w = v / r * n
    full, _ = pt.engine.curves(w)
    assert f == pytest.approx(full * n * MT.powertrain.efficiency / r, rel=1e-9)  # VW coastdown study eq. 6, a = 0
    i = MT.powertrain.engine.inertia_kg_m2 + MT.powertrain.gearbox_inertia_kg_m2
    assert m == pytest.approx(i * n * n / r**2, rel=1e-9)
    assert pt.engine_rpm == pytest.approx(w * RPM_PER_RAD_S)


def test_slipping_clutch_passes_its_capacity_and_then_locks():
    car = CarOnRollers(MT)
    pt = car.pt
    pt.gear, pt.clutch, pt.pedal = 1, 0.5, 0.3
    pt.engine_w = 2500 / RPM_PER_RAD_S
    v = 5 / 3.6
    f, _ = car.drive(v, 0.0, DT)
    n = MT.powertrain.ratios[0] * MT.powertrain.final_drive
    assert f == pytest.approx(0.5 * MT.powertrain.clutch_capacity_Nm * n * MT.powertrain.efficiency / MT.wheels.radius_m)
    for _ in range(300):
        car.drive(v, 0.0, DT)
    assert pt.locked and pt.engine_w == pytest.approx(v / MT.wheels.radius_m * n)


def test_neutral_passes_nothing():
    car = CarOnRollers(MT)
    car.pt.pedal = 1.0
    assert car.drive(20.0, 0.0, DT) == (0.0, 0.0)


def test_electric_torque_and_power_limits():
    car = CarOnRollers(EV)
    pt = car.pt
    pt.gear, pt.pedal = 1, 1.0
    r, n, eta = EV.wheels.radius_m, pt.n, EV.powertrain.efficiency
    f_low, _ = car.drive(5.0, 0.0, DT)
    assert f_low == pytest.approx(250 * n / r * eta)  # torque-limited
    v = 30.0
    f_high, _ = car.drive(v, 0.0, DT)
    assert f_high == pytest.approx(100e3 / (v / r * n) * n / r * eta)  # power-limited: P / v * eta
    assert f_high * v == pytest.approx(100e3 * eta)


def test_electric_regeneration_takes_the_driven_axle_brake_share():
    car = CarOnRollers(EV)
    car.pt.gear = 1
    car.brake = 0.1
    f, _ = car.drive(20.0, 0.0, DT)
    expected = 0.1 * EV.brakes.max_force_N * EV.brakes.driven_axle_share
    assert f == pytest.approx(-expected)
    assert car.pt.regen_force_N == pytest.approx(min(expected, car.pt.regen_available_N(20.0)))


def test_automatic_shifts_up_with_speed_and_later_at_full_pedal():
    car = CarOnRollers(AT)
    pt = car.pt
    pt.gear = 1  # D
    s = AT.powertrain.shift_schedule

    def gear_at(kmh, pedal):
        pt.pedal = pedal
        pt.selected = 1
        car.drive(kmh / 3.6, 0.0, DT)
        return pt.selected

    assert gear_at(s.upshift_kmh[0] - 1, 0.0) == 1
    assert gear_at(s.upshift_kmh[0] + 1, 0.0) == 2
    assert gear_at(s.upshift_kmh[0] + 1, 1.0) == 1  # full pedal holds the gear longer
    assert gear_at(200, 0.0) == len(AT.powertrain.ratios)


def test_tip_signal_selects_the_next_gear():
    car = CarOnRollers(AT)
    pt = car.pt
    pt.gear = 1
    car.drive(30 / 3.6, 0.0, DT)
    g = pt.selected
    pt.tip(+1)
    car.drive(30 / 3.6, 0.0, DT)
    assert pt.selected == g + 1


def test_actuator_delay_and_rate_limit():
    a = Actuator(rate_per_s=2.0, delay_s=0.05, dt=DT)
    positions = [a.follow(1.0) for _ in range(70)]
    assert positions[4] == 0.0  # still the command of 5 steps ago
    assert positions[5] == pytest.approx(0.02)  # then 2/s * 10 ms per step
    assert positions[54] == pytest.approx(1.0)


def test_gear_lever_passes_neutral():
    lever = GearLever(0.25)
    lever.select(2)
    seen = [lever.step(DT) for _ in range(30)]
    assert seen[0] == 0 and seen[-1] == 2 and seen.index(2) == 24
