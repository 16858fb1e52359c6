"""How the bench is controlled, one object per mode, each with one `step` per control period.

    Motoring          the bench drives the rollers along a ramp to a target speed (speed control)
    RoadSpeedControl  the road simulated in speed control: the road model's speed is the set point
                      (vehicle in the loop, docs/physics.md XIL-1..3)
    RoadForceControl  the road simulated in force control: the road's force as a brake force (RLS-1)
    ConstantBrake     a constant force on the rollers (a mode-1 calibration, BENCH-6)
    PerWheelRoad      the road simulated per wheel on a 4x4 or 4x2 bench (XIL-4)

`step(a_prev)` computes the set point, drives the bench one period and returns (speed, set speed,
set acceleration, tyre force); `a_prev` is the set acceleration of the period before, whatever mode
it came from. `Modes` switches between them as the statements ask. The modes are compiled with
modes.pxd's C types (the control step, scheduler/tick.py, calls `step` as a C method).
"""

from __future__ import annotations

from maneuver.control.road4 import wheel_signals as road4_wheel_signals
from maneuver.control.road_sim import tyre_force


def wheel_signals(sig, bench, road4, road: bool) -> None:
    """The per-wheel signals of `bench` and `road4` into `sig` (control/road4.py wheel_signals)."""
    road4_wheel_signals(sig, bench.speeds, bench.roller_of, road4, road)


class Mode:
    """A control mode: `step(a_prev)` -> (speed, set speed, set acceleration, tyre force)."""

    def step(self, a_prev: float) -> tuple:
        raise NotImplementedError


class Motoring(Mode):
    def __init__(self, world, sig):
        self.bench, self.road, self.road4, self.sig = world.bench, world.road, world.road4, sig
        self.dt = world.dt
        self.v_cmd = 0.0
        self.v_target = 0.0
        self.rate = world.bench.info.motoring_accel_mps2

    def step(self, a_prev: float) -> tuple:
        bench, road = self.bench, self.road
        dt = self.dt
        v = self.v_cmd
        step = self.rate * dt
        tgt = self.v_target
        if v < tgt:
            v = min(tgt, v + step)
            a_set = (v - self.v_cmd) / dt
        elif v > tgt:
            v = max(tgt, v - step)
            a_set = (v - self.v_cmd) / dt
        else:
            a_set = 0.0
        # the tyre force from the load cell, as the road model would derive it
        force = tyre_force(road.cal, road.m_roller, bench.load_cell_N, bench.speed_mps, a_prev)
        self.v_cmd = v
        bench.step(v, a_set)
        if self.road4 is not None:
            wheel_signals(self.sig, bench, self.road4, False)
        return bench.speed_mps, v, a_set, force


class RoadSpeedControl(Mode):
    def __init__(self, world):
        self.bench, self.road = world.bench, world.road

    def step(self, a_prev: float) -> tuple:
        bench, road = self.bench, self.road
        # a dyno that answers at once measured under an earlier command than the last: it says which
        accels = bench.accels_in_force
        v_set = road.update(bench.load_cell_N, bench.speed_mps, None if accels is None else accels[0])
        a_set = road.a
        bench.step(v_set, a_set)
        return bench.speed_mps, v_set, a_set, road.force_N


class RoadForceControl(Mode):
    def __init__(self, world):
        self.bench, self.road, self.rls = world.bench, world.road, world.rls

    def step(self, a_prev: float) -> tuple:
        bench, road, rls = self.bench, self.road, self.rls
        rls.extra_N = road.extra_N
        v_set = bench.speed_mps
        f_brake = rls.update(v_set, road)
        a_set = rls.a
        force = tyre_force(road.cal, road.m_roller, bench.load_cell_N, v_set, a_set)
        bench.step_force(f_brake)
        return bench.speed_mps, v_set, a_set, force


class ConstantBrake(Mode):
    def __init__(self, world):
        self.bench = world.bench
        self.force_N = 0.0

    def step(self, a_prev: float) -> tuple:
        bench = self.bench
        v_set = bench.speed_mps
        force = bench.load_cell_N
        bench.step_force(self.force_N)
        return bench.speed_mps, v_set, 0.0, force


class PerWheelRoad(Mode):
    def __init__(self, world, sig):
        self.bench, self.road, self.road4, self.sig = world.bench, world.road, world.road4, sig

    def step(self, a_prev: float) -> tuple:
        bench, road4 = self.bench, self.road4
        road4.extra_N = self.road.extra_N
        set_points = road4.update(bench.cells, bench.speeds, bench.accels_in_force)
        v_set = road4.V
        a_set = road4.a
        force = road4.force_N
        bench.step_each(set_points, road4.a_roll)
        wheel_signals(self.sig, bench, road4, True)
        return v_set, v_set, a_set, force


class Modes:
    """The mode the bench is in, and the switches the statements make between them."""

    def __init__(self, world, sig, force_control: bool):
        self.world, self.sig = world, sig
        self.motoring = Motoring(world, sig)
        self.constant_brake = ConstantBrake(world)
        if world.road4 is not None:  # a per-wheel bench simulates the road per wheel, in speed control
            self._road = self._road_force = PerWheelRoad(world, sig)
        else:
            self._road, self._road_force = RoadSpeedControl(world), RoadForceControl(world)
        self.road_mode = False  # the road is simulated (not motoring, not a constant brake)
        self.force_control = force_control  # the road is simulated in force control (classic RLS)
        self.braking = False  # a constant force on the rollers
        self.mode = self.motoring

    def _select(self) -> None:
        if self.road_mode:
            self.mode = self._road_force if self.force_control else self._road
        else:
            self.mode = self.constant_brake if self.braking else self.motoring

    def motor_to(self, v_target: float, rate: float) -> None:
        """The bench drives the rollers (and the car on them) to a speed along a ramp."""
        mot, w = self.motoring, self.world
        if self.braking or (self.road_mode and self.force_control):
            mot.v_cmd = self.sig.speed_mps  # from force control: start where the rollers are
        elif self.road_mode:
            mot.v_cmd = w.road4.V if w.road4 is not None else w.road.V
        self.road_mode = False
        self.braking = False
        mot.v_target = v_target
        mot.rate = rate
        self._select()

    def simulate_road(self) -> None:
        """The road simulated from the road-load model: the car rolls as it would on the road."""
        if not self.road_mode:
            w, v = self.world, self.sig.speed_mps
            w.road.reset(v, 0.0)
            w.rls.reset(v)
            if w.road4 is not None:
                w.road4.reset(v)
        self.road_mode = True
        self.braking = False
        self._select()

    def brake_with(self, force_N: float) -> None:
        """Force control with a constant braking force on the rollers (calibration mode 1)."""
        self.road_mode = False
        self.braking = True
        self.constant_brake.force_N = force_N
        self._select()

    def set_force_control(self, force: bool) -> None:
        """Speed control (vehicle in the loop) or force control (classic RLS) of the simulated road;
        a switch while the road is simulated restarts the road model from the rollers' speed."""
        if force != self.force_control and self.road_mode:
            self.road_mode = False
            self.force_control = force
            self.simulate_road()
        self.force_control = force
        self._select()
