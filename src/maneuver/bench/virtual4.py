# cython: boundscheck=False, wraparound=False
# (compiled: no index checks; an index here lies within its array by construction, and the lengths that come
# from outside are checked where they come in, in Rollers' constructor and advance)
"""The virtual 4x4 and 4x2 roller benches (IPEK XiL paper §3.1): four independently speed-controlled
rollers, one per wheel, or two (front and rear), each carrying both wheels of an axle, left and
right coupled. Each roller has its own machine, PI speed loop, load cell and encoder, as the
single-axle bench (BENCH-1..4, per roller); the car's four wheels turn on them (CAR-5).
"""

from __future__ import annotations

from array import array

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
        p0, p1, p2 = self._p
        self._rollers = Rollers(self.groups, self.roller_of, self.car.driven, self._m, p0, p1, p2, self._kp,
                                self._ki, self._f_max, self._cells)
        self._readings()

    def _readings(self) -> None:
        """The contract's readings, as attributes (read every control step)."""
        r = self._rollers
        self.speeds = r.encoder  # each roller's encoder, one control step late
        self.cells = r.cells
        self.distance_m = r.distance_m
        self.speed_mps = r.speed_mps
        self.load_cell_N = r.load_cell_N

    @property
    def vehicle(self) -> FourWheelCar:
        return self.car

    def open(self) -> None:
        pass

    def set_gear(self, gear: int) -> None:
        self.car.set_gear(gear)

    @property
    def v(self) -> list[float]:
        """The true surface speed of each roller."""
        return self._rollers.speeds()

    def wheel_speeds(self) -> list[float]:
        """The true surface speed under each wheel."""
        v = self._rollers.speeds()
        return [v[j] for j in self.roller_of]

    def step(self, set_speed_mps: float, set_accel_mps2: float) -> None:
        """The contract's single set point: every roller at the same speed (motoring)."""
        n = len(self.groups)
        self.step_each([set_speed_mps] * n, [set_accel_mps2] * n)

    def step_each(self, set_speeds: list[float], set_accels: list[float]) -> None:
        c0, c1, c2 = self._cal
        self._rollers.period(self.substeps, self.dt / self.substeps, self.car, set_speeds, set_accels, c0, c1, c2,
                             self.energy)
        self._readings()

    def close(self) -> None:
        """Rollers to rest; safe to call twice."""
        self._reset()



class Rollers:
    """Each roller's state, in arrays of doubles (typed when compiled): its surface speed now and
    one physics step before, its acceleration, its drive's integral, its set point at the end of the
    period before; this period's set points and machine forces; and the layout (each roller's wheels
    in order, how many of them are driven) as int arrays. And what the bench reads at the end of a
    period: each encoder (one period late) and load cell, their mean and sum, the distance."""

    def __init__(self, groups, roller_of, driven, m_roller: float, p0: float, p1: float, p2: float,
                 kp: float, ki: float, f_max: float, load_cells: list):
        n = len(groups)
        if len(roller_of) != 4 or any(not 0 <= j < n for j in roller_of) or len(load_cells) != n:
            raise ValueError(f"a layout of {n} rollers needs each of 4 wheels on one and a load cell each")
        self.n = n
        self.load_cells = list(load_cells)
        self.encoder = [0.0] * n
        self.cells = [0.0] * n
        self._last_v = [0.0] * n
        self.distance_m = self.speed_mps = self.load_cell_N = 0.0
        self.v, self.v_prev, self.a, self.integ = _zeros(n), _zeros(n), _zeros(n), _zeros(n)
        self.sp_prev, self.set_v, self.set_a, self.f_m = _zeros(n), _zeros(n), _zeros(n), _zeros(n)
        self.wheel_v, self.tyre, self.hold = _zeros(4), _zeros(4), _zeros(4)
        self.roller_of = array("i", roller_of)
        self.g_first = array("i", [sum(len(g) for g in groups[:j]) for j in range(n)])
        self.g_n = array("i", [len(g) for g in groups])
        self.g_wheels = array("i", [i for g in groups for i in g])
        self.g_driven = array("i", [sum(driven[i] for i in g) for g in groups])
        self.m_roller, self.p0, self.p1, self.p2 = m_roller, p0, p1, p2
        self.kp, self.ki, self.f_max = kp, ki, f_max
        # EN-1 over one control period (J), handed to the bench's ledger by account_into
        self.e_tractive = self.e_rollers = self.e_robot_brake = self.e_car_on_rollers = 0.0
        self.e_bench_parasitic = self.e_kinetic = 0.0

    def period(self, n_sub: int, h: float, car, set_speeds, set_accels, c0: float, c1: float, c2: float,
               energy) -> None:
        """One control period (advance), its EN-1 sums into the ledger `energy`, and the readings at
        its end: the encoders show the speeds at the end of the period before, each load cell reads
        its machine's force."""
        self.distance_m += self.advance(n_sub, h, car, set_speeds, set_accels, c0, c1, c2)
        self.account_into(energy)
        self.encoder = self._last_v
        self._last_v = self.speeds()
        v_sum = 0.0
        for j in range(self.n):
            v_sum += self.encoder[j]
        self.speed_mps = v_sum / self.n  # (as sum() / len())
        cells = []
        f_sum = 0.0
        for j in range(self.n):
            cell = self.load_cells[j]
            x = cell.read(-self.f_m[j])
            cells.append(x)
            f_sum += x
        self.cells = cells
        self.load_cell_N = f_sum  # (as sum(): 0.0 + each)

    def account_into(self, e) -> None:
        """Add this period's EN-1 sums to the ledger `e` (sim/energy.py PlantEnergy), and start again."""
        e.tractive += self.e_tractive
        e.rollers += self.e_rollers
        e.robot_brake += self.e_robot_brake
        e.car_on_rollers += self.e_car_on_rollers
        e.bench_parasitic += self.e_bench_parasitic
        e.kinetic += self.e_kinetic
        self.e_tractive = self.e_rollers = self.e_robot_brake = self.e_car_on_rollers = 0.0
        self.e_bench_parasitic = self.e_kinetic = 0.0

    def speeds(self) -> list[float]:
        """Each roller's surface speed now (m/s)."""
        return [self.v[j] for j in range(self.n)]

    def advance(self, n_sub: int, h: float, car, set_speeds, set_accels, c0: float, c1: float,
                c2: float) -> float:
        """The physics steps of one control period on every roller (BENCH-1..4 per roller, CAR-5):
        each roller's drive (feed-forward and PI, its force limit), the car's forces at each wheel,
        the rollers with the wheels on them (a braked standing wheel holds its roller). The state is
        advanced in place, f_m gets each machine's force; -> the distance covered (m)."""
        nr = self.n
        v, v_prev, a, integ, sp_prev = self.v, self.v_prev, self.a, self.integ, self.sp_prev
        set_v, set_a, f_m = self.set_v, self.set_a, self.f_m
        wheel_v, tyre, hold, roller_of = self.wheel_v, self.tyre, self.hold, self.roller_of
        g_first, g_n, g_wheels, g_driven = self.g_first, self.g_n, self.g_wheels, self.g_driven
        m_roller, p0, p1, p2 = self.m_roller, self.p0, self.p1, self.p2
        kp, ki, f_max = self.kp, self.ki, self.f_max
        if len(set_speeds) != nr or len(set_accels) != nr:  # (indices are not checked when compiled)
            raise ValueError(f"{nr} rollers need {nr} set speeds and accelerations, not {len(set_speeds)} and "
                             f"{len(set_accels)}")
        for j in range(nr):
            set_v[j] = set_speeds[j]
            set_a[j] = set_accels[j]
        own_loss, braking = car.own_loss_N, car.brake_N
        m_w = car.wheel_mass_kg
        v_still = STANDSTILL_MPS
        dist = 0.0
        for k in range(1, n_sub + 1):
            for i in range(4):
                wheel_v[i] = v[roller_of[i]]
            a_sum = 0.0
            for j in range(nr):
                a_sum += a[j]
            car.wheel_forces_into(wheel_v, a_sum / nr, h, tyre, hold)
            for j in range(nr):
                sp0 = sp_prev[j]
                sp = sp0 + (set_v[j] - sp0) * k / n_sub
                e = sp - v_prev[j]
                f = m_roller * set_a[j] + c0 + (c1 + c2 * sp) * sp + kp * e + ki * integ[j]
                if f > f_max:
                    f = f_max
                elif f < -f_max:
                    f = -f_max
                else:
                    integ[j] += e * h
                vj = v[j]
                loss = 0.0
                if vj > 0.0:
                    f0 = p0 if vj >= v_still else p0 * vj / v_still
                    loss = f0 + (p1 + p2 * vj) * vj
                t_sum = 0.0
                held = 0.0
                own = 0.0
                brake = 0.0
                for q in range(g_first[j], g_first[j] + g_n[j]):
                    i = g_wheels[q]
                    t_sum += tyre[i]
                    held += hold[i]
                    own += own_loss[i]
                    brake += braking[i]
                net = f + t_sum - loss
                m_turning = 0.0
                held_N = 0.0  # the part of `held` that acts on the turning roller (EN-1)
                if held > 0.0 and abs(net) <= held:  # braked wheels standing on it hold the roller
                    aj = 0.0
                    v_new = 0.0
                else:
                    if held > 0.0:
                        held_N = held if net > 0.0 else -held
                        net -= held_N
                    m_turning = m_w * g_n[j] + car.coupled_now_kg * g_driven[j]
                    aj = net / (m_roller + m_turning)
                    v_new = max(0.0, vj + aj * h)
                self._account(t_sum, own, brake, vj, v_new, f, loss, held_N, m_roller + m_turning, h)
                a[j] = aj
                v_prev[j] = vj
                v[j] = v_new
                f_m[j] = f
            v_sum = 0.0
            for j in range(nr):
                v_sum += v[j]
            dist += v_sum / nr * h
        for j in range(nr):
            sp_prev[j] = set_v[j]
        return dist

    def _account(self, t_sum: float, own: float, brake: float, v: float, v_new: float, f: float, loss: float,
                 held_N: float, m_kg: float, h: float) -> None:
        """EN-1 for a roller's physics step: the wheels' net force on it (t_sum) split back into CAR-5's
        parts (the powertrain's drive, `brake` the service brake on its turning wheels, `own` the car's
        own loss), and `held_N` the brake of standing wheels that acted on the turning roller; each force
        times the roller's mean speed."""
        w = 0.5 * (v + v_new) * h
        self.e_tractive += (t_sum + own + brake) * w
        self.e_robot_brake += (brake + held_N) * w
        self.e_car_on_rollers += own * w
        self.e_bench_parasitic += loss * w
        self.e_rollers += f * w
        self.e_kinetic += 0.5 * m_kg * (v_new * v_new - v * v)


def _zeros(n: int) -> array:
    return array("d", bytes(8 * n))
