"""The virtual roller bench: a full implementation of the bench contract, not a mock.

2WD single axle (roller-bench thesis section 3.2.6): a roller with its inertia and a true quadratic parasitic
loss, an electric machine under a PI speed controller with inertia and loss feed-forward and a
force limit, a load cell with seeded noise and resolution, an encoder that reports the speed one
control step late (roller-bench thesis section 4.1), and the simulated car standing on the roller.
Equations: docs/physics.md, BENCH-1..BENCH-4.
"""

from __future__ import annotations

from array import array

import numpy as np

from maneuver.bench.contract import Bench, bench_info
from maneuver.bench.load_cell import LoadCell
from maneuver.model.benches import BENCH_KINDS
from maneuver.params.bench import Bench as BenchParams
from maneuver.sim.car import STANDSTILL_MPS, CarOnRollers
from maneuver.sim.energy import PlantEnergy


class VirtualBench(Bench):
    KIND = BENCH_KINDS["virtual"]

    def __init__(self, params: BenchParams, car: CarOnRollers | None, dt: float, seed: int = 0,
                 noise: bool = True, physics_dt: float | None = None):
        self._layout(params)
        self.params = params
        self.car = car
        self.dt = dt
        # the plant and the drive's speed loop are integrated at the physics step, a whole fraction
        # of the control period
        self.substeps = max(1, round(dt / physics_dt)) if physics_dt else 1
        self.physics_dt = dt / self.substeps
        self.info = bench_info(params)
        self.cell = LoadCell(params.load_cell, np.random.Generator(np.random.PCG64(seed)), noise)
        p0, p1, p2 = params.parasitic_loss.coefficients().si()  # the truth, hidden from the procedures
        self._roller = Roller(params.roller_mass_kg, p0, p1, p2, params.speed_controller.kp_N_per_mps,
                              params.speed_controller.ki_N_per_m, params.machine.force_limit_N,
                              params.encoder_delay_steps, self.cell)
        self._roller.calibrate(*self.info.calibration.si())
        self._opened = False
        self.energy = PlantEnergy()  # where the energy on the rollers went (EN-1, EN-2)
        # what every period of the roller's needs, held by it (one call a control step, no lookups here)
        r = self._roller
        r.n, r.h, r.car, r.energy = self.substeps, self.physics_dt, car, self.energy
        self.speed_mps = 0.0
        self.load_cell_N = 0.0
        self.force_saturated = False

    # ---- contract
    def open(self) -> None:
        self._opened = True

    def set_gear(self, gear: int) -> None:
        if self.car is not None:
            self.car.set_gear(gear)

    def set_calibration(self, c) -> None:
        super().set_calibration(c)
        self._roller.calibrate(*c.si())  # the drive's feed-forward uses the bench's calibration

    def mount(self, car: CarOnRollers | None) -> None:
        """Another car on the rollers (at rest), or none."""
        self.car = self._roller.car = car

    @property
    def vehicle(self) -> CarOnRollers | None:
        """The car's actuators and its own readings (engine speed), as the driver robot reaches them."""
        return self.car

    @property
    def speeds(self) -> list[float]:
        return [self.speed_mps]  # one roller

    @property
    def cells(self) -> list[float]:
        return [self.load_cell_N]

    def step(self, set_speed_mps: float, set_accel_mps2: float) -> None:
        """One control period: ``substeps`` physics steps of the drive's speed loop and the plant
        (the set point ramps linearly across them), then one encoder and one load-cell reading."""
        _period(self, self._roller, set_speed_mps, set_accel_mps2, False, 0.0)

    def step_force(self, brake_force_N: float) -> None:
        """One control period in force control (BENCH-6): the machine brakes the roller with this
        tangential force (negative: drives it), held over the period, within its limit."""
        r = self._roller
        _period(self, r, r.sp_prev, 0.0, True, -brake_force_N)

    @property
    def distance_m(self) -> float:
        return self._roller.distance_m

    @property
    def saturated_steps(self) -> int:
        """Control periods at the force limit, since the bench was opened."""
        return self._roller.saturated_steps

    def close(self) -> None:
        """Rollers to rest. The virtual rig simply stops; a second call does nothing more."""
        if self._opened:
            self._opened = False
        self._roller.stop()
        self.speed_mps = 0.0

    @property
    def true_speed_mps(self) -> float:
        return self._roller.v


class Roller:
    """The roller's state and its drive (typed when compiled): its surface speed now and one physics
    step before, its acceleration, the drive's integral and last set point, the encoder's history,
    the last load-cell reading; the roller's mass, the true parasitic loss, the drive's gains, force
    limit and calibrated feed-forward. One `period` a control period."""

    def __init__(self, m_roller: float, p0: float, p1: float, p2: float, kp: float, ki: float, f_max: float,
                 delay: int, cell: LoadCell):
        self.m_roller, self.p0, self.p1, self.p2 = m_roller, p0, p1, p2
        self.kp, self.ki, self.f_max = kp, ki, f_max
        self.c0 = self.c1 = self.c2 = 0.0
        self.cell = cell
        self.v = self.v_prev = self.sp_prev = self.a = self.integ = 0.0
        self.hn = delay + 1
        self.history = array("d", bytes(8 * self.hn))
        self.hi = 0
        self.speed_mps = 0.0
        self.load_cell_N = 0.0
        self.distance_m = 0.0
        self.saturated = False
        self.saturated_steps = 0
        self.n, self.h, self.car, self.energy = 1, 0.0, None, None  # the bench's (VirtualBench)

    def calibrate(self, c0: float, c1: float, c2: float) -> None:
        self.c0, self.c1, self.c2 = c0, c1, c2

    def stop(self) -> None:
        """At rest, the encoder's history cleared."""
        self.v = self.v_prev = self.sp_prev = 0.0
        self.speed_mps = 0.0
        for i in range(self.hn):
            self.history[i] = 0.0

    def period(self, set_speed_mps: float, set_accel_mps2: float, force_control: bool, force_cmd: float) -> None:
        """The `n` physics steps of `h` s of one control period (BENCH-1..BENCH-4, BENCH-6), with the car
        and the ledger the bench gave: the drive's controller, the machine's force limit, roller + car;
        then the encoder (`delay` control steps late) and the load cell (the machine's force at the
        period's end, braking positive). In force control `force_cmd` is the machine's force, held over
        the period. EN-1 goes into `energy` (each force times the step's mean speed; the losses split by
        the car's coefficients and the bench's)."""
        n, h, car, energy = self.n, self.h, self.car, self.energy
        sp0 = self.sp_prev
        dsp = (set_speed_mps - sp0) / n
        ff0 = self.m_roller * set_accel_mps2 + self.c0  # the feed-forward's part constant over the period
        l0, l1, l2 = self.p0, self.p1, self.p2
        m_static = self.m_roller
        mounted = car
        if car is not None:
            l0, l1, l2 = l0 + car.c0, l1 + car.c1, l2 + car.c2
            m_static += car.mass_on_rollers_kg
            if car.pt is None and car.brake <= 0.0:
                car = None  # the car only rolls: its losses and inertia are all there is
        c1, c2, kp, ki, f_max = self.c1, self.c2, self.kp, self.ki, self.f_max
        v, v_prev, a, integ = self.v, self.v_prev, self.a, self.integ
        v_still = STANDSTILL_MPS
        saturated = False
        f_m = 0.0
        dist = 0.0
        e_drive = e_machine = e_brake = e_kinetic = m0 = m1 = m2 = 0.0
        f_brake = 0.0
        for j in range(1, n + 1):
            sp = sp0 + dsp * j
            # drive controller: feed-forward of the bench's own inertia and calibrated loss, PI on the
            # error against its encoder (one physics step late)
            if force_control:
                e = 0.0
                f_m = force_cmd
            else:
                e = sp - v_prev
                f_m = ff0 + (c1 + c2 * sp) * sp + kp * e + ki * integ
            if f_m > f_max:
                f_m, saturated = f_max, True
            elif f_m < -f_max:
                f_m, saturated = -f_max, True
            else:
                integ += e * h  # anti-windup: integrate only while unsaturated
            # physics of roller + car (same surface speed: no slip on a 2WD single roller)
            if car is not None:
                f_drive, m_coupled = car.drive(v, a, h)
                f_brake = car.brake_force_N
                f_m_total, m_total = f_m + f_drive, m_static + m_coupled
            else:  # the car only rolls (a coastdown, or no car): nothing to add
                f_drive = f_brake = 0.0
                f_m_total, m_total = f_m, m_static
            fade = 0.0
            if v > 0.0:
                f0 = l0 if v >= v_still else l0 * v / v_still
                fade = 1.0 if v >= v_still else v / v_still
                a = (f_m_total - (f0 + (l1 + l2 * v) * v)) / m_total
            else:
                a = f_m_total / m_total
            v_prev = v
            v = v + a * h
            if v < 0.0:
                v = 0.0
            dist += v * h
            w = 0.5 * (v_prev + v) * h  # EN-1: each force times the step's mean speed
            e_drive += (f_drive + f_brake) * w
            e_brake += f_brake * w
            e_machine += f_m * w
            e_kinetic += 0.5 * m_total * (v * v - v_prev * v_prev)
            m0 += fade * w
            m1 += v_prev * w
            m2 += v_prev * v_prev * w
        self.v, self.v_prev, self.a, self.integ = v, v_prev, a, integ
        if mounted is not None:
            energy.car_on_rollers += mounted.c0 * m0 + mounted.c1 * m1 + mounted.c2 * m2
        energy.bench_parasitic += self.p0 * m0 + self.p1 * m1 + self.p2 * m2
        energy.tractive += e_drive
        energy.rollers += e_machine
        energy.robot_brake += e_brake
        energy.kinetic += e_kinetic
        self.sp_prev = v if force_control else set_speed_mps  # speed control takes over from here
        self.saturated = saturated
        if saturated:
            self.saturated_steps += 1
        self.distance_m += dist
        # encoder: report the speed `delay` control steps back
        hi = self.hi
        self.history[hi] = v
        hi += 1
        if hi == self.hn:
            hi = 0
        self.hi = hi
        self.speed_mps = self.history[hi]  # the oldest entry
        self.load_cell_N = self.cell.read(-f_m)


def _period(bench: VirtualBench, r: Roller, set_speed_mps: float, set_accel_mps2: float, force_control: bool,
            force_cmd: float) -> None:
    """The roller's period, then the contract's readings as the bench's attributes (read every step)."""
    r.period(set_speed_mps, set_accel_mps2, force_control, force_cmd)
    bench.speed_mps = r.speed_mps
    bench.load_cell_N = r.load_cell_N
    bench.force_saturated = r.saturated
