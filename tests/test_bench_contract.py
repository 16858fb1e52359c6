"""One contract suite for every bench adapter (bench/contract.py): the single-axle virtual bench, the
4x4 and 4x2 virtual benches, and the CAN bench over python-can's virtual bus (a real bus in memory)
against the dyno peer serving in a thread (a real peer, with the virtual bench's physics).

What the runner relies on, each adapter must do: say what it is (KIND, layout, info), report per
roller, follow a speed set point, do or clearly refuse each optional capability, stop on close, twice.
"""

from __future__ import annotations

import threading
import uuid
from pathlib import Path

import can
import pytest

from maneuver.bench import bench_factory
from maneuver.bench.can_bench import CanBench
from maneuver.bench.contract import Bench, BenchInfo
from maneuver.bench.dyno_sim import DynoPeer
from maneuver.errors import BenchInitError
from maneuver.model.benches import BENCH_KINDS, LAYOUTS
from maneuver.params.bench import load_bench, resolve_bench
from maneuver.params.vehicle import load_vehicle
from maneuver.sim.car import CarOnRollers, FourWheelCar
from maneuver.sim.roadload import Coefficients

ROOT = Path(__file__).resolve().parent.parent
DT = 0.01
# adapter id -> (bench file, vehicle file)
ADAPTERS = {
    "virtual_2wd": ("single_roller_2wd", "compact_1l0_mt.toml"),
    "virtual_4x4": ("awd_4x4", "awd_suv_ev.toml"),
    "virtual_4x2": ("awd_4x2", "awd_suv_ev.toml"),
    "can_2wd": ("can_2wd", "compact_1l0_mt.toml"),
    "can_4x4": ("can_4x4", "awd_suv_ev.toml"),
}


def _car(params, vehicle):
    return FourWheelCar(vehicle) if LAYOUTS[params.layout].per_axle else CarOnRollers(vehicle)


@pytest.fixture(params=list(ADAPTERS), ids=list(ADAPTERS))
def adapter(request):
    """-> (the bench, its bench file's parameters); a CAN bench comes with its peer serving."""
    name, veh = ADAPTERS[request.param]
    params = load_bench(resolve_bench(name))
    vehicle = load_vehicle(ROOT / "vehicles" / veh)
    if params.kind != "can":
        yield bench_factory(params.kind)(params, _car(params, vehicle), DT, seed=1, noise=False), params
        return
    channel = f"contract-{uuid.uuid4().hex}"
    peer_bus, host_bus = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    peer = DynoPeer(params, vehicle, peer_bus, DT, seed=1, noise=False)
    stop = threading.Event()
    thread = threading.Thread(target=peer.serve, args=(stop,), daemon=True)
    thread.start()
    try:
        yield CanBench(params, _car(params, vehicle), DT, bus=host_bus), params
    finally:
        stop.set()
        thread.join(5.0)
        host_bus.shutdown()
        peer_bus.shutdown()


def _ramp(bench: Bench, v_end: float, rate: float = 2.0, hold_s: float = 3.0) -> None:
    v = 0.0
    for _ in range(int((v_end / rate + hold_s) / DT)):
        v = min(v_end, v + rate * DT)
        bench.step(v, rate if v < v_end else 0.0)


def test_it_says_what_it_is(adapter):
    bench, params = adapter
    assert bench.KIND is BENCH_KINDS[params.kind]
    assert params.layout in bench.KIND.layouts
    assert bench.layout is LAYOUTS[params.layout]
    info = bench.info
    assert isinstance(info, BenchInfo)
    assert (info.name, info.layout, info.rollers) == (params.name, params.layout, bench.layout.rollers)
    assert info.roller_mass_kg == pytest.approx(params.roller.inertia_kg_m2 / params.roller.radius_m ** 2)
    assert info.speed_limit_mps == pytest.approx(params.machine.speed_limit_kmh / 3.6)
    assert info.calibration == params.calibration.coefficients()
    # every wheel stands on exactly one roller
    assert sorted(i for g in bench.groups for i in g) == [0, 1, 2, 3]
    assert all(i in bench.groups[bench.roller_of[i]] for i in range(4))


def test_it_reports_per_roller_and_follows_a_speed_set_point(adapter):
    bench, _ = adapter
    with bench:
        assert bench.faulted is None
        _ramp(bench, 15.0)
        n = bench.layout.rollers
        assert len(bench.speeds) == n and len(bench.cells) == n
        assert bench.speed_mps == pytest.approx(15.0, abs=0.05)
        assert all(v == pytest.approx(15.0, abs=0.1) for v in bench.speeds)
        assert bench.load_cell_N == pytest.approx(sum(bench.cells))
        assert bench.distance_m > 0.0


def test_each_roller_its_own_set_point(adapter):
    bench, _ = adapter
    with bench:
        n = bench.layout.rollers
        targets = [8.0 + j for j in range(n)]
        v = [0.0] * n
        for _ in range(1000):
            v = [min(t, x + 2.0 * DT) for t, x in zip(targets, v)]
            bench.step_each(v, [2.0 if x < t else 0.0 for x, t in zip(v, targets)])
        # the rollers follow their own set points (the car's tyres couple them: within 1 m/s)
        assert bench.speeds == pytest.approx(targets, abs=1.0)
        assert n == 1 or bench.speeds[-1] > bench.speeds[0]


def test_force_control_or_a_clear_refusal(adapter):
    bench, _ = adapter
    with bench:
        _ramp(bench, 10.0)
        if "force_control" not in bench.KIND.capabilities or bench.layout.per_axle:
            if "force_control" not in bench.KIND.capabilities:
                with pytest.raises(BenchInitError, match="no force control"):
                    bench.step_force(100.0)
            return
        v0 = bench.speed_mps
        for _ in range(200):
            bench.step_force(800.0)  # braking: the rollers slow down
        assert bench.speed_mps < v0 - 0.5


def test_calibration_is_replaced(adapter):
    bench, _ = adapter
    new = Coefficients(1.0, 0.01, 0.001)
    bench.set_calibration(new)
    assert bench.info.calibration == new


def test_change_car_or_a_clear_refusal(adapter):
    bench, params = adapter
    other = load_vehicle(ROOT / "vehicles" / "van_3300.toml")
    if "change_car" in bench.KIND.capabilities:
        bench.mount(CarOnRollers(other))
        assert bench.vehicle.vehicle is other
    else:
        with pytest.raises(BenchInitError, match="cannot change the car"):
            bench.mount(CarOnRollers(other))


def test_the_driver_robot_reaches_the_car(adapter):
    bench, _ = adapter
    car = bench.vehicle
    assert "driver_robot" in bench.KIND.capabilities
    assert car is not None and car.pt is not None  # the compact and the SUV are drivable
    bench.set_gear(1)
    assert car.gear == 1 or bench.KIND.name == "can"  # over CAN the gear goes out in the next frame


def test_close_is_safe_twice_and_leaves_the_rollers_at_rest(adapter):
    bench, _ = adapter
    with bench:
        _ramp(bench, 10.0, hold_s=0.5)
        assert bench.speed_mps > 5.0
        stops_itself = bench.emergency_stop()
        assert isinstance(stops_itself, bool)
        assert stops_itself == bench.KIND.real_time  # a real bench stops itself; a virtual one is ramped
    bench.close()
    if not bench.KIND.real_time:
        assert bench.speed_mps == 0.0
    assert bench.frames is None or bench.frames["sent"] > 0
