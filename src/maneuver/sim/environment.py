"""The road and the air around the simulated car, and the road load they cause in physical form.

Pure physics (docs/physics.md, PHY-1..PHY-6): air density from temperature and pressure,
aerodynamic drag with the wind's component along the driving direction, rolling resistance with
the models of the VW coastdown study (eqs. 8-14) or a constant, grade, curve resistance in a bend, and the
roller-curvature correction of rolling resistance on the bench (IPEK XiL paper eq. 1).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

G = 9.80665  # m/s^2
R_AIR = 287.058  # J/(kg K), specific gas constant of dry air
T_REF_K = 293.15  # 20 degC: where a vehicle file's rolling-resistance coefficient holds

#: the rolling-resistance models of the VW coastdown study (eqs. 8-14), by name; their index is the
#: `model` of rolling_coefficient
ROLLING_NAMES = ("seed002_eq8", "seed002_eq9", "seed002_eq10", "seed002_eq11", "seed002_eq12", "seed002_eq13",
                 "seed002_eq14")


def rolling_coefficient(model: int, v: float) -> float:
    """f_r(V), V in m/s, of the model ROLLING_NAMES[model]: VW coastdown study eqs. 8-14 as printed
    there (eq. 10's constant term reads 0.09e-2)."""
    if model == 0:
        return 0.013 + 6.5e-6 / 3.6 * v
    if model == 1:
        return 0.011 + 0.01944 * math.pow(0.0223694 * v, 2.5)  # (not **: compiled, a complex power)
    if model == 2:
        return 0.09e-2 + 2e-5 * v / 3.6 + 4e-12 * (v / 3.6) ** 4
    if model == 3:
        return 0.01 + 2.24e-4 * v
    if model == 4:
        return 0.0136 + 1.44e-7 * v * v
    if model == 5:
        return 0.015 + 7e-6 * v * v
    if model == 6:
        return 0.01 * (1.0 + v / 576.0)
    raise ValueError(f"no rolling-resistance model {model} (ROLLING_NAMES has {len(ROLLING_NAMES)})")


#: f_r(V), V in m/s, of each model by name
ROLLING_MODELS: dict[str, Callable[[float], float]] = {
    name: functools.partial(rolling_coefficient, k) for k, name in enumerate(ROLLING_NAMES)}


def air_density(temperature_K: float, pressure_Pa: float) -> float:
    """PHY-1: rho = p / (R T); 1.225 kg/m^3 at 15 degC and 101.325 kPa."""
    return pressure_Pa / (R_AIR * temperature_K)


def wind_along(wind_mps: float, wind_from_rad: float) -> float:
    """PHY-2: the wind's component against the driving direction (0 rad: straight head wind)."""
    return wind_mps * math.cos(wind_from_rad)


def aero_force(rho: float, cd_area_m2: float, v: float, head_wind_mps: float) -> float:
    """PHY-2: 1/2 rho Cd A v_rel |v_rel|, v_rel = v + the head-wind component."""
    v_rel = v + head_wind_mps
    return 0.5 * rho * cd_area_m2 * v_rel * abs(v_rel)


def roller_curvature_factor(wheel_radius_m: float, roller_radius_m: float) -> float:
    """PHY-5, IPEK XiL paper eq. 1: rolling resistance on a drum is (1 + r / R)^(1/2) times the flat road's."""
    return math.sqrt(1.0 + wheel_radius_m / roller_radius_m)


def curve_resistance(mass_kg: float, v: float, radius_m: float, cornering_stiffness_N_per_rad: float) -> float:
    """PHY-6: in a steady bend the axles run at slip angles alpha = F_y / C (F_y = m v^2 / R shared by
    the two axles); the tyres' lateral forces then have a component F_y sin(alpha) against the travel,
    summed over both axles: F_curve = sum F_y,i^2 / C_i  [S: Mitschke/Wallentowitz, cornering resistance]."""
    if radius_m <= 0.0:
        return 0.0
    f_y = mass_kg * v * v / radius_m
    per_axle = 0.5 * f_y
    return 2.0 * per_axle * math.sin(per_axle / cornering_stiffness_N_per_rad)


class Environment:
    """What the sequence sets: wind, grade, bend, air, surfaces, and changes to the vehicle."""

    __slots__ = ("wind_mps", "wind_from_rad", "grade", "bend_radius_m", "bend_left", "temperature_K",
                 "pressure_Pa", "surface", "cd", "frontal_area_m2", "mass_kg", "trailer_kg", "rolling", "version")

    def __init__(self) -> None:
        object.__setattr__(self, "version", 0)
        self.wind_mps = 0.0
        self.wind_from_rad = 0.0
        self.grade = 0.0
        self.bend_radius_m = 0.0  # 0: straight
        self.bend_left = True
        self.temperature_K = 293.15
        self.pressure_Pa = 101325.0
        self.surface = ["dry_asphalt"] * 4  # front left, front right, rear left, rear right
        self.cd: float | None = None  # None: the vehicle file's value
        self.frontal_area_m2: float | None = None
        self.mass_kg: float | None = None
        self.trailer_kg = 0.0
        self.rolling: str | float | None = None  # None: the vehicle file's model (a name, or f_r)

    def __setattr__(self, name: str, value) -> None:
        """Each setting counts up `version`: the road model takes its forces' factors again only then
        (sim/physical_load.py), not each step. (A surface changed in place is seen by the wheels'
        tyre laws, which compare each wheel's surface each step.)"""
        object.__setattr__(self, name, value)
        object.__setattr__(self, "version", getattr(self, "version", 0) + 1)  # (a copy's, being filled in)

    def head_wind_mps(self) -> float:
        return wind_along(self.wind_mps, self.wind_from_rad)

    def rho(self) -> float:
        return air_density(self.temperature_K, self.pressure_Pa)
