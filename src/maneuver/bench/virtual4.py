"""The virtual 4x4 and 4x2 roller benches (seed 000 §3.1): four independently speed-controlled
rollers, one per wheel, or two (front and rear), each carrying both wheels of an axle, left and
right coupled. Each roller has its own machine, PI speed loop, load cell and encoder, as the
single-axle bench (BENCH-1..4, per roller); the car's four wheels turn on them (CAR-5).
"""

from __future__ import annotations

import numpy as np

from maneuver.bench.contract import Bench, bench_info
from maneuver.bench.load_cell import LoadCell
from maneuver.model.benches import BENCH_KINDS
from maneuver.params.bench import Bench as BenchParams
from maneuver.sim.car import STANDSTILL_MPS, FourWheelCar
from maneuver.sim.energy import PlantEnergy


class VirtualMultiRollerBench(Bench):
    KIND = BENCH_KINDS["virtual_multi"]

    def __init__(self, params: BenchParams, car: FourWheelCar, dt: float, seed: int = 0, noise: bool = True,
                 physics_dt: float | None = None):
        self._layout(params)
        self.params = params
        self.car = car
        self.dt = dt
        self.substeps = max(1, round(dt / physics_dt)) if physics_dt else 1
        self.info = bench_info(params)
        self._m = params.roller_mass_kg
        self._p = params.parasitic_loss.coefficients().si()
        self._cal = self.info.calibration.si()
        self._kp, self._ki = params.speed_controller.kp_N_per_mps, params.speed_controller.ki_N_per_m
        self._f_max = params.machine.force_limit_N
        rng = np.random.Generator(np.random.PCG64(seed))
        self._cells = [LoadCell(params.load_cell, rng, noise) for _ in self.groups]
        self.energy = PlantEnergy()  # where the energy on the rollers went (EN-1, EN-2)
        self._reset()

    def _reset(self) -> None:
        n = len(self.groups)
        self.v = [0.0] * n
        self.v_prev = [0.0] * n
        self.integ = [0.0] * n
        self.a = [0.0] * n
        self.sp_prev = [0.0] * n
        self.speeds = [0.0] * n  # encoder, one control step late
        self.cells = [0.0] * n
        self._last_v = [0.0] * n
        self.distance_m = 0.0
        self.speed_mps = 0.0
        self.load_cell_N = 0.0

    @property
    def vehicle(self) -> FourWheelCar:
        return self.car

    def open(self) -> None:
        pass

    def set_gear(self, gear: int) -> None:
        self.car.set_gear(gear)

    def wheel_speeds(self) -> list[float]:
        """The true surface speed under each wheel."""
        return [self.v[j] for j in self.roller_of]

    def step(self, set_speed_mps: float, set_accel_mps2: float) -> None:
        """The contract's single set point: every roller at the same speed (motoring)."""
        n = len(self.groups)
        self.step_each([set_speed_mps] * n, [set_accel_mps2] * n)

    def step_each(self, set_speeds: list[float], set_accels: list[float]) -> None:
        n_sub = self.substeps
        h = self.dt / n_sub
        c0, c1, c2 = self._cal
        p0, p1, p2 = self._p
        car = self.car
        m_w = car.wheel_mass_kg
        f_m = [0.0] * len(self.groups)
        dist = 0.0
        for k in range(1, n_sub + 1):
            wheel_v = self.wheel_speeds()
            a_mean = sum(self.a) / len(self.a)
            tyre, hold = car.wheel_forces(wheel_v, a_mean, h)
            for j, g in enumerate(self.groups):
                sp0 = self.sp_prev[j]
                sp = sp0 + (set_speeds[j] - sp0) * k / n_sub
                e = sp - self.v_prev[j]
                f = self._m * set_accels[j] + c0 + (c1 + c2 * sp) * sp + self._kp * e + self._ki * self.integ[j]
                if f > self._f_max:
                    f = self._f_max
                elif f < -self._f_max:
                    f = -self._f_max
                else:
                    self.integ[j] += e * h
                v = self.v[j]
                loss = 0.0
                if v > 0.0:
                    f0 = p0 if v >= STANDSTILL_MPS else p0 * v / STANDSTILL_MPS
                    loss = f0 + (p1 + p2 * v) * v
                net = f + sum(tyre[i] for i in g) - loss
                held = sum(hold[i] for i in g)
                m_turning = 0.0
                held_N = 0.0  # the part of `held` that acts on the turning roller (EN-1)
                if held > 0.0 and abs(net) <= held:  # braked wheels standing on it hold the roller
                    a = 0.0
                    v_new = 0.0
                else:
                    if held > 0.0:
                        held_N = held if net > 0.0 else -held
                        net -= held_N
                    m_turning = m_w * len(g) + car.coupled_now_kg * sum(car.driven[i] for i in g)
                    a = net / (self._m + m_turning)
                    v_new = max(0.0, v + a * h)
                self._account(g, tyre, wheel_v, v, v_new, f, loss, held_N, self._m + m_turning, h)
                self.a[j] = a
                self.v_prev[j] = v
                self.v[j] = v_new
                f_m[j] = f
            dist += sum(self.v) / len(self.v) * h
        self.sp_prev = list(set_speeds)
        self.distance_m += dist
        self.speeds = self._last_v  # the encoder: the speed at the end of the previous control step
        self._last_v = list(self.v)
        self.cells = [cell.read(-f) for cell, f in zip(self._cells, f_m)]
        self.speed_mps = sum(self.speeds) / len(self.speeds)
        self.load_cell_N = sum(self.cells)

    def _account(self, g, tyre: list[float], wheel_v: list[float], v: float, v_new: float, f: float, loss: float,
                 held_N: float, m_kg: float, h: float) -> None:
        """EN-1 for one roller's physics step: the wheels' net force on it split back into CAR-5's
        parts (the powertrain's drive, the service brake on a turning wheel, the car's own loss), and
        `held_N` the brake of standing wheels that acted on the turning roller; each force times the
        roller's mean speed."""
        car, e = self.car, self.energy
        w = 0.5 * (v + v_new) * h
        l0, l1, l2 = car.loss
        own = brake = 0.0
        for i in g:
            vi = wheel_v[i]
            if vi > 0.0:
                own += (l0 if vi >= STANDSTILL_MPS else l0 * vi / STANDSTILL_MPS) + (l1 + l2 * vi) * vi
            b = car.brake * car.brake_share[i] + car.extra_brake[i] * 0.5
            if vi >= STANDSTILL_MPS and b > 0.0:
                brake += b * car.brake_max_N
        e.tractive += (sum(tyre[i] for i in g) + own + brake) * w
        e.robot_brake += (brake + held_N) * w
        e.car_on_rollers += own * w
        e.bench_parasitic += loss * w
        e.rollers += f * w
        e.kinetic += 0.5 * m_kg * (v_new * v_new - v * v)

    def close(self) -> None:
        """Rollers to rest; safe to call twice."""
        self._reset()
