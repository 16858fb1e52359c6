"""The road-load simulation's resistance in physical form, for the environment of the moment.

F_M,set(V) = F_road(V, environment) - F_car,est(V): the road's resistance from physics (PHY-2..6)
less what the car is estimated to lose by itself on the rollers, from the same physics (its
driven axle's rolling resistance on the drum, PHY-5, and its drive-line drag). Built from the
vehicle file's [physical] table, which is data-sheet knowledge, never the hidden [on_rollers].
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import math

from maneuver.sim import environment as envm
from maneuver.sim.environment import aero_force, curve_resistance, rolling_coefficient
from maneuver.sim.roadload import KMH_PER_MPS

_G, _KMH_PER_MPS = envm.G, KMH_PER_MPS  # the same, C doubles when compiled (physical_load.pxd): used every step

if TYPE_CHECKING:  # parameter files are read, never imported, by the plant
    from maneuver.params.vehicle import Vehicle


class PhysicalRoadLoad:
    def __init__(self, vehicle: Vehicle, env: envm.Environment, roller_radius_m: float | None,
                 driven_wheels: int = 2):
        """`roller_radius_m` None: the road only (no estimate of the car on a drum)."""
        ph = vehicle.physical
        self.ph = ph
        self.vehicle = vehicle
        self.env = env
        # the file's rolling model: its index in ROLLING_NAMES, or -1 and its constant
        self._file_model = -1 if ph.rolling_resistance == "constant" else \
            envm.ROLLING_NAMES.index(ph.rolling_resistance)
        self._file_c = ph.rolling_coefficient
        self.k_roller = envm.roller_curvature_factor(vehicle.wheels.radius_m, roller_radius_m) \
            if roller_radius_m is not None else float("nan")
        share = {"front": ph.front_axle_load_share, "rear": 1.0 - ph.front_axle_load_share, "both": 1.0}
        self.driven_share = share[ph.driven_axle]
        self.k_pressure = vehicle.wheels.rolling_pressure_factor  # PHY-8: the test's tyre pressure
        self._drag_N, self._drag_N_per_kmh = ph.drive_line_drag_N, ph.drive_line_drag_N_per_kmh
        self._fz_driven = self.driven_share * vehicle.mass.test_mass_kg * envm.G
        self._stiffness = ph.cornering_stiffness_N_per_rad
        self._seen, self._taken = -1, None
        self._take_environment()

    def _current(self) -> None:
        env = self.env
        if env.version != self._seen or env is not self._taken:
            self._take_environment()

    def _take_environment(self) -> None:
        """What the forces take from the environment and the vehicle, each time a setting changed
        it (Environment.version): the hot loop then reads numbers, not parameter objects."""
        env, ph = self.env, self.ph
        x = env.rolling
        if x is None:
            self._model, self._c = self._file_model, self._file_c
        elif isinstance(x, float):
            self._model, self._c = -1, x
        elif x in envm.ROLLING_NAMES:
            self._model, self._c = envm.ROLLING_NAMES.index(x), 0.0
        else:
            raise KeyError(x)  # (the checker names the known models)
        m = (env.mass_kg if env.mass_kg is not None else self.vehicle.mass.test_mass_kg) + env.trailer_kg
        self._m = m
        theta = math.atan(env.grade)
        self._cos_theta = math.cos(theta)
        self._grade_N = m * envm.G * math.sin(theta)
        # PHY-7: warmer tyres roll easier (the road's ambient; the car's own tyres on the drum stay at
        # the test cell's temperature, so car_on_rollers_estimate has no such factor)
        self._k_t = 1.0 + ph.rolling_temperature_coefficient_per_K * (env.temperature_K - envm.T_REF_K)
        cd = env.cd if env.cd is not None else ph.cd
        area = env.frontal_area_m2 if env.frontal_area_m2 is not None else ph.frontal_area_m2
        self._rho, self._cd_area, self._head_wind = env.rho(), cd * area, env.head_wind_mps()
        self._radius = env.bend_radius_m
        self._seen, self._taken = env.version, env  # last: a take cut short is taken again

    def f_r(self, v: float) -> float:
        """The tyres' rolling-resistance coefficient: the file's model, or the one the sequence set,
        at the test's tyre pressure (PHY-8)."""
        self._current()
        return self._rolling(v)

    def _rolling(self, v: float) -> float:
        """f_r(v) from the factors taken (the public methods see to it that they are current)."""
        return (self._c if self._model < 0 else rolling_coefficient(self._model, v)) * self.k_pressure

    def mass_kg(self) -> float:
        self._current()
        return self._m

    def road_force(self, v: float) -> float:
        """PHY-2..4, 6, 7: aero with wind + rolling (cos theta) + grade (sin theta) + curve + drive line."""
        self._current()
        m = self._m
        f = aero_force(self._rho, self._cd_area, v, self._head_wind)  # aero_N, the factors current
        if v > 0.0:
            f += self._rolling(v) / self._k_t * m * _G * self._cos_theta + self.drive_line_N(v)
            f += curve_resistance(m, v, self._radius, self._stiffness)
        return f + self._grade_N

    def aero_N(self, v: float) -> float:
        """The aerodynamic part of road_force (PHY-2), for the energy ledger (EN-3)."""
        self._current()
        return aero_force(self._rho, self._cd_area, v, self._head_wind)

    def grade_N(self) -> float:
        """The grade part of road_force (PHY-4), for the energy ledger (EN-3)."""
        self._current()
        return self._grade_N

    def drive_line_N(self, v: float) -> float:
        """The drive line's drag in neutral at the tyre: a constant and its rise with speed; the same on
        the road and on the rollers (the driven wheels turn it in both)."""
        return self._drag_N + self._drag_N_per_kmh * v * _KMH_PER_MPS

    def car_on_rollers_estimate(self, v: float) -> float:
        """PHY-5: the driven axle's rolling resistance on the drum, and the drive-line drag."""
        if v <= 0.0:
            return 0.0
        self._current()
        return self._rolling(v) * self._fz_driven * self.k_roller + self.drive_line_N(v)

    def __call__(self, v: float) -> float:
        return self.road_force(v) - self.car_on_rollers_estimate(v)


def reference_road_load(vehicle: Vehicle) -> Callable[[float], float]:
    """F(v), v in m/s: the car's resistance from its [physical] table on a flat road in still air at
    20 degC and 101.325 kPa (NBR 10312's reference conditions): aero, rolling, drive line."""
    return PhysicalRoadLoad(vehicle, envm.Environment(), None).road_force
