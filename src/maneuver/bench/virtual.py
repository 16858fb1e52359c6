"""The virtual roller bench: a full implementation of the bench contract, not a mock.

2WD single axle (roller-bench thesis section 3.2.6): a roller with its inertia and a true quadratic parasitic
loss, an electric machine under a PI speed controller with inertia and loss feed-forward and a
force limit, a load cell with seeded noise and resolution, an encoder that reports the speed one
control step late (roller-bench thesis section 4.1), and the simulated car standing on the roller.
Equations: docs/physics.md, BENCH-1..BENCH-4.
"""

from __future__ import annotations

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
        self._m_roller = params.roller_mass_kg
        self._p = params.parasitic_loss.coefficients().si()  # the truth, hidden from the procedures
        self._cal = self.info.calibration.si()
        self._kp = params.speed_controller.kp_N_per_mps
        self._ki = params.speed_controller.ki_N_per_m
        self._f_max = params.machine.force_limit_N
        self.cell = LoadCell(params.load_cell, np.random.Generator(np.random.PCG64(seed)), noise)
        self._delay = params.encoder_delay_steps
        self._opened = False
        self.energy = PlantEnergy()  # where the energy on the rollers went (EN-1, EN-2)
        self._reset_state()

    def _reset_state(self) -> None:
        self._v = 0.0
        self._v_prev = 0.0
        self._sp_prev = 0.0
        self._a = 0.0
        self._integ = 0.0
        self._history = [0.0] * (self._delay + 1)
        self._hn = self._delay + 1
        self._hi = 0
        self.speed_mps = 0.0
        self.load_cell_N = 0.0
        self.distance_m = 0.0
        self.force_saturated = False
        self.saturated_steps = 0  # control periods at the force limit, since the bench was opened

    # ---- contract
    def open(self) -> None:
        self._opened = True

    def set_gear(self, gear: int) -> None:
        if self.car is not None:
            self.car.set_gear(gear)

    def set_calibration(self, c) -> None:
        super().set_calibration(c)
        self._cal = c.si()  # the drive's feed-forward uses the bench's calibration

    def mount(self, car: CarOnRollers | None) -> None:
        """Another car on the rollers (at rest), or none."""
        self.car = car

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
        self._advance(set_speed_mps, set_accel_mps2, None)

    def step_force(self, brake_force_N: float) -> None:
        """One control period in force control (BENCH-6): the machine brakes the roller with this
        tangential force (negative: drives it), held over the period, within its limit."""
        self._advance(self._sp_prev, 0.0, -brake_force_N)

    def _advance(self, set_speed_mps: float, set_accel_mps2: float, force_cmd: float | None) -> None:
        n = self.substeps
        sp0 = self._sp_prev
        car = self.car
        p0, p1, p2 = self._p
        m_static = self._m_roller
        if car is not None:
            p0, p1, p2 = p0 + car.c0, p1 + car.c1, p2 + car.c2
            m_static += car.mass_on_rollers_kg
            if car.pt is None and car.brake <= 0.0:
                car = None  # the car only rolls: its losses and inertia are all there is
        c0, c1, c2 = self._cal
        v, v_prev, a, integ, f_m, saturated, dist, drive, machine, brake, kinetic, m0, m1, m2 = substeps(
            n, self.physics_dt, self._v, self._v_prev, self._a, self._integ, sp0, (set_speed_mps - sp0) / n,
            self._m_roller * set_accel_mps2 + c0, c1, c2, self._kp, self._ki, self._f_max,
            force_cmd is not None, 0.0 if force_cmd is None else force_cmd, p0, p1, p2, m_static, car)
        self._v, self._v_prev, self._a, self._integ = v, v_prev, a, integ
        self._account(drive, machine, brake, kinetic, m0, m1, m2)
        self._sp_prev = set_speed_mps if force_cmd is None else v  # speed control takes over from here
        self.force_saturated = saturated
        if saturated:
            self.saturated_steps += 1
        self.distance_m += dist
        # encoder: report the speed `delay` control steps back
        hist = self._history
        hi = self._hi
        hist[hi] = v
        hi += 1
        if hi == self._hn:
            hi = 0
        self._hi = hi
        self.speed_mps = hist[hi]  # the oldest entry
        # load cell: machine force at the end of the period, braking positive, noise and resolution
        self.load_cell_N = self.cell.read(-f_m)

    def _account(self, drive: float, machine: float, brake: float, kinetic: float, m0: float, m1: float,
                 m2: float) -> None:
        """EN-1: the period's sums into the ledger, the losses split by the car's coefficients and the
        bench's (the car on the rollers now: a 'change car' changes them)."""
        p0, p1, p2 = self._p
        e = self.energy
        car = self.car
        if car is not None:
            e.car_on_rollers += car.c0 * m0 + car.c1 * m1 + car.c2 * m2
        e.bench_parasitic += p0 * m0 + p1 * m1 + p2 * m2
        e.tractive += drive
        e.rollers += machine
        e.robot_brake += brake
        e.kinetic += kinetic

    def close(self) -> None:
        """Rollers to rest. The virtual rig simply stops; a second call does nothing more."""
        if self._opened:
            self._opened = False
        self._v = self._v_prev = self._sp_prev = 0.0
        self.speed_mps = 0.0
        self._history = [0.0] * (self._delay + 1)

    @property
    def true_speed_mps(self) -> float:
        return self._v


def substeps(n, h, v, v_prev, a, integ, sp0, dsp, ff0, c1, c2, kp, ki, f_max, force_control, force_cmd,
             l0, l1, l2, m_static, car):
    """The physics steps of one control period (BENCH-1..BENCH-4, BENCH-6): the drive's controller,
    the machine's force limit, roller + car. `ff0` is the feed-forward's part that is constant over
    the period (the roller's inertia and the calibration's c0), `l0..l2` the bench's and the car's
    losses together, `car` None when the car only rolls (its inertia is in `m_static`).
    -> (v, v_prev, a, integ, f_m, saturated, dist) at the end of the period, then its energy (EN-1):
    the powertrain's, the machine's and the service brake's work, the kinetic change and the speed
    moments of the losses (each force times the step's mean speed)."""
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
    return v, v_prev, a, integ, f_m, saturated, dist, e_drive, e_machine, e_brake, e_kinetic, m0, m1, m2
