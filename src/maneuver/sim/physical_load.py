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
from maneuver.sim.roadload import KMH_PER_MPS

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
        self._file_f_r = (lambda v, c=ph.rolling_coefficient: c) if ph.rolling_resistance == "constant" \
            else envm.ROLLING_MODELS[ph.rolling_resistance]
        self.k_roller = envm.roller_curvature_factor(vehicle.wheels.radius_m, roller_radius_m) \
            if roller_radius_m is not None else math.nan
        share = {"front": ph.front_axle_load_share, "rear": 1.0 - ph.front_axle_load_share, "both": 1.0}
        self.driven_share = share[ph.driven_axle]
        self.k_pressure = vehicle.wheels.rolling_pressure_factor  # PHY-8: the test's tyre pressure

    def f_r(self, v: float) -> float:
        """The tyres' rolling-resistance coefficient: the file's model, or the one the sequence set,
        at the test's tyre pressure (PHY-8)."""
        x = self.env.rolling
        if x is None:
            return self._file_f_r(v) * self.k_pressure
        return (x if isinstance(x, float) else envm.ROLLING_MODELS[x](v)) * self.k_pressure

    def mass_kg(self) -> float:
        env = self.env
        return (env.mass_kg if env.mass_kg is not None else self.vehicle.mass.test_mass_kg) + env.trailer_kg

    def road_force(self, v: float) -> float:
        """PHY-2..4, 6: aero with wind + rolling (cos theta) + grade (sin theta) + curve + drive line."""
        env, ph = self.env, self.ph
        m = self.mass_kg()
        theta = math.atan(env.grade)
        f = self.aero_N(v)
        if v > 0.0:
            # PHY-7: warmer tyres roll easier (the road's ambient; the car's own tyres on the drum stay
            # at the test cell's temperature, so car_on_rollers_estimate has no such factor)
            k_t = 1.0 + ph.rolling_temperature_coefficient_per_K * (env.temperature_K - envm.T_REF_K)
            f += self.f_r(v) / k_t * m * envm.G * math.cos(theta) + self.drive_line_N(v)
            f += envm.curve_resistance(m, v, env.bend_radius_m, ph.cornering_stiffness_N_per_rad)
        return f + self.grade_N()

    def aero_N(self, v: float) -> float:
        """The aerodynamic part of road_force (PHY-2), for the energy ledger (EN-3)."""
        env, ph = self.env, self.ph
        cd = env.cd if env.cd is not None else ph.cd
        area = env.frontal_area_m2 if env.frontal_area_m2 is not None else ph.frontal_area_m2
        return envm.aero_force(env.rho(), cd * area, v, env.head_wind_mps())

    def grade_N(self) -> float:
        """The grade part of road_force (PHY-4), for the energy ledger (EN-3)."""
        return self.mass_kg() * envm.G * math.sin(math.atan(self.env.grade))

    def drive_line_N(self, v: float) -> float:
        """The drive line's drag in neutral at the tyre: a constant and its rise with speed; the same on
        the road and on the rollers (the driven wheels turn it in both)."""
        return self.ph.drive_line_drag_N + self.ph.drive_line_drag_N_per_kmh * v * KMH_PER_MPS

    def car_on_rollers_estimate(self, v: float) -> float:
        """PHY-5: the driven axle's rolling resistance on the drum, and the drive-line drag."""
        if v <= 0.0:
            return 0.0
        fz = self.driven_share * self.vehicle.mass.test_mass_kg * envm.G
        return self.f_r(v) * fz * self.k_roller + self.drive_line_N(v)

    def __call__(self, v: float) -> float:
        return self.road_force(v) - self.car_on_rollers_estimate(v)


def reference_road_load(vehicle: Vehicle) -> Callable[[float], float]:
    """F(v), v in m/s: the car's resistance from its [physical] table on a flat road in still air at
    20 degC and 101.325 kPa (NBR 10312's reference conditions): aero, rolling, drive line."""
    return PhysicalRoadLoad(vehicle, envm.Environment(), None).road_force
