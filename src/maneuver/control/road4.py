"""Road-load simulation with four virtual wheels, in speed control on a 4x4 (or 4x2) bench.

Each control step (docs/physics.md WH-5, XIL-4):
1. per roller, the tyre force from its load cell (XIL-1), split evenly over the wheels it carries;
   adding back the wheel's own inertia and the estimated drum loss gives the drive force of each
   wheel as it would act on the road;
2. normal loads (WH-1), wheel paths in a bend (WH-2), slip (WH-3) and tyre forces mu(s) Fz on each
   wheel's surface (WH-4);
3. each virtual wheel turns with its drive force less its road force, integrated implicitly (the
   tyre is stiff: a wheel's mass is ten kilograms, the slope of its force thousands of N per m/s);
   a locked differential makes an axle's two wheels one;
4. the body moves with the sum of the tyre forces less the road load (aero, rolling, grade, curve);
5. each roller's set point is its virtual wheel's surface speed: the real wheel turns as on the road,
   slip included (IPEK XiL paper: slip is played to the car by the roller).
"""

from __future__ import annotations

from array import array

from maneuver.params.vehicle import Vehicle
from maneuver.control.road_sim import tyre_force
from maneuver.sim.friction import force_and_slope
from maneuver.sim.wheels import normal_loads, path_speeds, slip, surface_law
from maneuver.sim.environment import Environment
from maneuver.sim.physical_load import PhysicalRoadLoad
from maneuver.sim.roadload import Coefficients


class FourWheelRoadModel:
    """Compiled with road4.pxd's C types; the per-wheel state is in arrays of doubles (front left,
    front right, rear left, rear right), the per-roller set accelerations too."""

    def __init__(self, vehicle: Vehicle, env: Environment, groups, roller_mass_kg: float,
                 calibration: Coefficients, roller_radius_m: float, wheel_mass_kg: float, inertia_kg: float,
                 dt: float, locked_axles: tuple[bool, bool] = (False, False), a_max: float = 20.0):
        self.vehicle, self.env, self.groups, self.dt = vehicle, env, groups, dt
        self.load = PhysicalRoadLoad(vehicle, env, roller_radius_m)
        ph = vehicle.physical
        self.ph = ph
        self.m_roller = roller_mass_kg
        self.cal = calibration.si()
        # the virtual wheel turns with its own inertia and its roller's: the bench cannot hide the
        # roller from the tyre faster than its drive can follow (IPEK XiL paper: the free-spinning roller
        # accelerates at about 10 m/s^2 on ice)
        self._extra = roller_mass_kg / max(len(g) for g in groups)
        self.m_w = wheel_mass_kg + self._extra
        self.m_body = inertia_kg
        self.m_tyre = wheel_mass_kg
        self.a_max = a_max
        self.locked = locked_axles
        self._locked_front, self._locked_rear = bool(locked_axles[0]), bool(locked_axles[1])
        self._share, self._cog_m = ph.front_axle_load_share, ph.cog_height_m
        self._wheelbase_m, self._track_m = ph.wheelbase_m, ph.track_width_m
        # each roller's wheels, in order, as int arrays
        self._g_first = array("i", [sum(len(g) for g in groups[:j]) for j in range(len(groups))])
        self._g_n = array("i", [len(g) for g in groups])
        self._g_wheels = array("i", [i for g in groups for i in g])
        self.V = 0.0
        self.a = 0.0
        self.w = _zeros(4)  # virtual wheel surface speeds
        self.a_w = _zeros(4)
        self.a_roll = _zeros(len(groups))
        self.slip = _zeros(4)
        self.fz = _zeros(4)
        self.f_tyre = _zeros(4)
        self.path = _zeros(4)
        self._drive, self._slope, self._new_w = _zeros(4), _zeros(4), _zeros(4)
        # the tyre law under each wheel (c1..c5), looked up again when the sequence changes a surface
        self._surface = [None] * 4
        self._coef = _zeros(20)
        self._views()
        self.extra_N = 0.0
        self.force_N = 0.0

    def _views(self) -> None:
        """(compiled: typed views of the state arrays; interpreted: the arrays themselves)"""
        self._w, self._a_w, self._a_roll, self._slip = self.w, self.a_w, self.a_roll, self.slip
        self._fz, self._f_tyre, self._path = self.fz, self.f_tyre, self.path

    def reset(self, v: float) -> None:
        self.V = v
        self.a = 0.0
        for i in range(4):
            self.w[i] = v
            self.a_w[i] = 0.0
        for j in range(len(self.a_roll)):
            self.a_roll[j] = 0.0

    def _tyre_laws(self) -> None:
        """c1..c5 of the surface under each wheel, when the sequence has changed one."""
        surfaces = self.env.surface
        for i in range(4):
            x = surfaces[i]
            if x is not self._surface[i]:
                self._surface[i] = x
                for k, c in enumerate(surface_law(x).coefficients()):
                    self._coef[5 * i + k] = c

    def update(self, cells: list[float], speeds: list[float], accels: list[float] | None = None) -> list[float]:
        """One control step: load cells and encoders of each roller -> set points of each roller.
        `accels`: each roller's set acceleration in force while its cell was read, where the bench
        names it (a dyno answering at once); None: the last ones set (``a_roll``)."""
        self._tyre_laws()
        h = self.dt
        m = self.load.mass_kg()
        self.force_N = self._drive_forces(cells, speeds, accels)
        self._tyres(m)
        self._wheels(h)
        # 4. the body: tyre forces less the road load (the drum estimate was added to the wheels)
        f_tyre = self._f_tyre
        f_road = self.load.road_force(self.V) + self.extra_N
        self.a = (0.0 + f_tyre[0] + f_tyre[1] + f_tyre[2] + f_tyre[3] - f_road) / self.m_body  # as sum()
        self.V = max(0.0, self.V + self.a * h)
        # 5. one set point per roller: the mean of the virtual wheels it carries
        return self._set_points()

    def _drive_forces(self, cells, speeds, accels) -> float:
        """1. each wheel's drive force from its roller's load cell (XIL-1), its inertia and its share
        of the drum-loss estimate; -> the sum of the rollers' tyre forces."""
        cal = self.cal
        m_roller, m_wheel = self.m_roller, self.m_tyre + self._extra
        w, a_w, a_roll, drive = self._w, self._a_w, self._a_roll, self._drive
        total_fx = 0.0
        for j in range(len(self.groups)):
            v = speeds[j]
            fx = tyre_force(cal, m_roller, cells[j], v, a_roll[j] if accels is None else accels[j])  # XIL-1
            total_fx += fx
            n = self._g_n[j]
            for q in range(self._g_first[j], self._g_first[j] + n):
                i = self._g_wheels[q]
                est = self.load.car_on_rollers_estimate(max(w[i], 0.0)) / 4.0
                # the roller's share of the virtual wheel's inertia is fed by its own inertial force:
                # at a steady acceleration the tyre then passes what the wheel alone would pass
                drive[i] = fx / n + m_wheel * a_w[i] + est
        return total_fx

    def _tyres(self, m: float) -> None:
        """2. normal loads (WH-1), wheel paths (WH-2), slip (WH-3) and tyre forces (WH-4)."""
        env = self.env
        V = self.V
        radius = env.bend_radius_m
        left = env.bend_left
        a_y = V * V / radius if radius > 0.0 else 0.0
        fz, path = self._fz, self._path
        fz[0], fz[1], fz[2], fz[3] = normal_loads(m, self._share, self.a, a_y if left else -a_y, self._cog_m,
                                                  self._wheelbase_m, self._track_m)
        path[0], path[1], path[2], path[3] = path_speeds(V, radius, left, self._track_m)
        w, slips, coef = self._w, self._slip, self._coef
        for i in range(4):
            s = slip(w[i], path[i])
            slips[i] = s
            k = 5 * i
            self._f_tyre[i], self._slope[i] = force_and_slope(
                coef[k], coef[k + 1], coef[k + 2], coef[k + 3], coef[k + 4], s, path[i], fz[i])

    def _wheels(self, h: float) -> None:
        """3. the wheels, implicitly: w' = w + h (D - F - k (w' - w)) / m_w; a locked differential
        makes an axle's two wheels one; then the tyre forces at the new wheel speeds."""
        w, new_w, drive, forces, slopes = self._w, self._new_w, self._drive, self._f_tyre, self._slope
        m_w = self.m_w
        for i in range(4):
            new_w[i] = w[i]
        for a in range(0, 4, 2):
            b = a + 1
            if (self._locked_front if a == 0 else self._locked_rear):
                dw = h * (drive[a] + drive[b] - forces[a] - forces[b]) / (
                    2 * m_w + h * (max(0.0, slopes[a]) + max(0.0, slopes[b])))
                new_w[a] += dw
                new_w[b] += dw
            else:
                new_w[a] += h * (drive[a] - forces[a]) / (m_w + h * max(0.0, slopes[a]))
                new_w[b] += h * (drive[b] - forces[b]) / (m_w + h * max(0.0, slopes[b]))
        # a roller cannot spin faster than its machine can accelerate it (IPEK XiL paper: a free-spinning
        # roller on ice accelerates at about 10 m/s^2): the virtual wheel is held to that
        lim = self.a_max * h
        a_w = self._a_w
        for i in range(4):
            o = w[i]
            n = max(0.0, o + max(-lim, min(lim, new_w[i] - o)))
            # the tyre force at the new wheel speed (the implicit step's linearisation): the body gets
            # exactly what the wheels gave up, so the step adds no inertia of its own
            forces[i] = forces[i] + max(0.0, slopes[i]) * (n - o)
            a_w[i] = (n - o) / h
            w[i] = n

    def _set_points(self) -> list[float]:
        w, a_w, a_roll = self._w, self._a_w, self._a_roll
        out = []
        for j in range(len(self.groups)):
            n = self._g_n[j]
            sp = 0.0
            acc = 0.0
            for q in range(self._g_first[j], self._g_first[j] + n):
                sp += w[self._g_wheels[q]]
                acc += a_w[self._g_wheels[q]]
            out.append(sp / n)
            a_roll[j] = acc / n
        return out


def wheel_signals(sig, rollers, roller_of, road4: FourWheelRoadModel, road: bool) -> None:
    """Per-wheel signals into `sig` (record/signals.py): the measured rollers, and the virtual wheels
    (while motoring they roll with the rollers, without slip; their tyre forces and loads stay as they
    were). Each slot by name: compiled, each is a store of a C double."""
    fl, fr, rl, rr = rollers[roller_of[0]], rollers[roller_of[1]], rollers[roller_of[2]], rollers[roller_of[3]]
    sig.roller_speed_fl, sig.roller_speed_fr, sig.roller_speed_rl, sig.roller_speed_rr = fl, fr, rl, rr
    if not road:
        sig.wheel_speed_fl, sig.wheel_speed_fr, sig.wheel_speed_rl, sig.wheel_speed_rr = fl, fr, rl, rr
        sig.slip_fl = sig.slip_fr = sig.slip_rl = sig.slip_rr = 0.0
        return
    w, s, f, z = road4._w, road4._slip, road4._f_tyre, road4._fz
    sig.wheel_speed_fl, sig.wheel_speed_fr, sig.wheel_speed_rl, sig.wheel_speed_rr = w[0], w[1], w[2], w[3]
    sig.slip_fl, sig.slip_fr, sig.slip_rl, sig.slip_rr = s[0], s[1], s[2], s[3]
    sig.tyre_force_fl, sig.tyre_force_fr, sig.tyre_force_rl, sig.tyre_force_rr = f[0], f[1], f[2], f[3]
    sig.normal_load_fl, sig.normal_load_fr, sig.normal_load_rl, sig.normal_load_rr = z[0], z[1], z[2], z[3]


def _zeros(n: int) -> array:
    return array("d", bytes(8 * n))
