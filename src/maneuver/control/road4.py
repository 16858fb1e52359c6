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
   slip included (seed 000: slip is played to the car by the roller).
"""

from __future__ import annotations

from maneuver.params.vehicle import Vehicle
from maneuver.sim import wheels as wh
from maneuver.sim.environment import Environment
from maneuver.sim.physical_load import PhysicalRoadLoad
from maneuver.control.road_sim import tyre_force
from maneuver.sim.roadload import Coefficients


class FourWheelRoadModel:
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
        # roller from the tyre faster than its drive can follow (seed 000: the free-spinning roller
        # accelerates at about 10 m/s^2 on ice)
        self._extra = roller_mass_kg / max(len(g) for g in groups)
        self.m_w = wheel_mass_kg + self._extra
        self.m_body = inertia_kg
        self.m_tyre = wheel_mass_kg
        self.a_max = a_max
        self.locked = locked_axles
        self.V = 0.0
        self.a = 0.0
        self.w = [0.0] * 4  # virtual wheel surface speeds
        self.a_w = [0.0] * 4
        self.a_roll = [0.0] * len(groups)
        self.slip = [0.0] * 4
        self.fz = [0.0] * 4
        self.f_tyre = [0.0] * 4
        self.path = [0.0] * 4
        self.extra_N = 0.0
        self.force_N = 0.0

    def reset(self, v: float) -> None:
        self.V = v
        self.w = [v] * 4
        self.a = 0.0
        self.a_w = [0.0] * 4
        self.a_roll = [0.0] * len(self.groups)

    def update(self, cells: list[float], speeds: list[float]) -> list[float]:
        """One control step: load cells and encoders of each roller -> set points of each roller."""
        ph, env, h = self.ph, self.env, self.dt
        m = self.load.mass_kg()
        # 1. drive force of each wheel
        drive = [0.0] * 4
        total_fx = 0.0
        for j, g in enumerate(self.groups):
            v = speeds[j]
            fx = tyre_force(self.cal, self.m_roller, cells[j], v, self.a_roll[j])
            total_fx += fx
            for i in g:
                est = self.load.car_on_rollers_estimate(max(self.w[i], 0.0)) / 4.0
                # the roller's share of the virtual wheel's inertia is fed by its own inertial force:
                # at a steady acceleration the tyre then passes what the wheel alone would pass
                drive[i] = fx / len(g) + (self.m_tyre + self._extra) * self.a_w[i] + est
        self.force_N = total_fx
        # 2. loads, paths, slip, tyre forces
        a_y = self.V * self.V / env.bend_radius_m if env.bend_radius_m > 0.0 else 0.0
        self.fz = wh.normal_loads(m, ph.front_axle_load_share, self.a, a_y if env.bend_left else -a_y,
                                  ph.cog_height_m, ph.wheelbase_m, ph.track_width_m)
        self.path = wh.path_speeds(self.V, env.bend_radius_m, env.bend_left, ph.track_width_m)
        forces, slopes = [0.0] * 4, [0.0] * 4
        for i in range(4):
            self.slip[i] = wh.slip(self.w[i], self.path[i])
            forces[i], slopes[i] = wh.tyre_force(env.surface[i], self.slip[i], self.path[i], self.fz[i])
        self.f_tyre = forces
        # 3. the wheels, implicitly: w' = w + h (D - F - k (w' - w)) / m_w
        new_w = list(self.w)
        for axle, (a, b) in enumerate(((0, 1), (2, 3))):
            if self.locked[axle]:
                dw = h * (drive[a] + drive[b] - forces[a] - forces[b]) / (
                    2 * self.m_w + h * (max(0.0, slopes[a]) + max(0.0, slopes[b])))
                new_w[a] += dw
                new_w[b] += dw
            else:
                for i in (a, b):
                    new_w[i] += h * (drive[i] - forces[i]) / (self.m_w + h * max(0.0, slopes[i]))
        # a roller cannot spin faster than its machine can accelerate it (seed 000: a free-spinning
        # roller on ice accelerates at about 10 m/s^2): the virtual wheel is held to that
        lim = self.a_max * h
        new_w = [max(0.0, o + max(-lim, min(lim, n - o))) for n, o in zip(new_w, self.w)]
        # the tyre forces at the new wheel speeds (the implicit step's linearisation): the body gets
        # exactly what the wheels gave up, so the step adds no inertia of its own
        forces = [f + max(0.0, k) * (n - o) for f, k, n, o in zip(forces, slopes, new_w, self.w)]
        self.f_tyre = forces
        self.a_w = [(n - o) / h for n, o in zip(new_w, self.w)]
        self.w = new_w
        # 4. the body: tyre forces less the road load (the drum estimate was added to the wheels)
        f_road = self.load.road_force(self.V) + self.extra_N
        self.a = (sum(forces) - f_road) / self.m_body
        self.V = max(0.0, self.V + self.a * h)
        # 5. one set point per roller: the mean of the virtual wheels it carries
        out = []
        for j, g in enumerate(self.groups):
            sp = sum(self.w[i] for i in g) / len(g)
            out.append(sp)
            self.a_roll[j] = sum(self.a_w[i] for i in g) / len(g)
        return out
