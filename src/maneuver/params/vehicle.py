"""Vehicle parameter files (TOML), validated by pydantic. Units are in the key names.

A vehicle file holds two kinds of numbers, and docs/vehicles.md says which is which:
- what the lab knows from the data sheet (test mass, target road load, dyno set coefficients);
- the hidden truth of the *simulated* car on the rollers (its own losses there), which only the
  virtual bench uses. A real bench never reads it; the bench logic in maneuver never does either.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from maneuver.params import tomlfile
from maneuver.params.powertrain import Brakes, Driver, Powertrain
from maneuver.sim.roadload import Coefficients
from maneuver.params.strict import Strict


#: NBR 10312's estimate of the rotating parts' equivalent mass when it is not known: 3 % of M
ROTATING_SHARE_ESTIMATE = 0.03


class Mass(Strict):
    test_mass_kg: float = Field(gt=100.0, le=60000.0, description="test mass (inertia class) M")
    rotating_mass_kg: float | None = Field(
        default=None, ge=0.0, le=5000.0,
        description="equivalent mass of all rotating parts; default the larger of 3 % of M (NBR 10312, "
                    "J2263) and the modelled rotating parts (MASS-1); never below those parts (checked)")


class RoadLoadCoefficients(Strict):
    f0_N: float = Field(ge=-2000.0, le=5000.0)
    f1_N_per_kmh: float = Field(default=0.0, ge=-20.0, le=20.0)
    f2_N_per_kmh2: float = Field(ge=-1.0, le=2.0)

    def coefficients(self) -> Coefficients:
        return Coefficients(self.f0_N, self.f1_N_per_kmh, self.f2_N_per_kmh2)


class TargetRoadLoad(RoadLoadCoefficients):
    f0_N: float = Field(gt=0.0, le=5000.0, description="road-load constant term F0")
    f2_N_per_kmh2: float = Field(ge=0.0, le=2.0, description="road-load quadratic term F2")

    @model_validator(mode="after")
    def _positive(self) -> "TargetRoadLoad":
        # A target that reaches zero force would never end a coastdown: reject it here.
        c = self.coefficients()
        for v_kmh in range(0, 251, 5):
            if c.force_at_kmh(float(v_kmh)) <= 0.0:
                raise ValueError(f"the target road load is not positive at {v_kmh} km/h")
        return self


class Wheels(Strict):
    radius_m: float = Field(gt=0.15, le=0.8, description="dynamic rolling radius of the driven wheels")
    driven_axle_inertia_kg_m2: float = Field(
        ge=0.0, le=50.0, description="inertia turning with the driven wheels on the rollers in neutral")
    non_driven_axle_inertia_kg_m2: float | None = Field(
        default=None, ge=0.0, le=50.0,
        description="the other axle's wheels, hubs and brake discs; None: as the driven axle's (the same "
                    "wheels); not used when both axles are driven (driven_axle_inertia_kg_m2 has all four)")
    tyre_pressure_bar: float | None = Field(
        default=None, gt=0.8, le=6.0, description="inflation pressure of the test; None: the nominal one")
    tyre_pressure_nominal_bar: float = Field(
        default=2.3, gt=0.8, le=6.0, description="the pressure the file's rolling losses were measured at")
    rolling_pressure_exponent: float = Field(
        default=-0.3, ge=-1.0, le=0.0, description="alpha of f_r ~ p^alpha (PHY-8, SAE J2452's pressure term)")

    @property
    def rolling_pressure_factor(self) -> float:
        """PHY-8: the tyres' rolling resistance at the test pressure over that at the nominal one."""
        if self.tyre_pressure_bar is None:
            return 1.0
        return (self.tyre_pressure_bar / self.tyre_pressure_nominal_bar) ** self.rolling_pressure_exponent


class Physical(Strict):
    """The road load in physical form (docs/physics.md PHY-1..9), beside or instead of coefficients."""

    cd: float = Field(gt=0.05, le=2.0, description="aerodynamic drag coefficient")
    frontal_area_m2: float = Field(gt=0.5, le=15.0)
    rolling_resistance: str = Field(default="constant", description="'constant' or a the VW coastdown study model name")
    rolling_coefficient: float = Field(default=0.01, gt=0.0, le=0.1, description="f_r for 'constant'")
    front_axle_load_share: float = Field(default=0.6, gt=0.2, lt=0.8, description="static weight on the front axle")
    driven_axle: Literal["front", "rear", "both"] = "front"
    wheelbase_m: float = Field(default=2.7, gt=1.5, le=6.0)
    cog_height_m: float = Field(default=0.55, gt=0.2, le=2.0)
    track_width_m: float = Field(default=1.55, gt=1.0, le=2.5)
    cornering_stiffness_N_per_rad: float = Field(default=80000.0, gt=5000.0, le=500000.0, description="per axle")
    drive_line_drag_N: float = Field(default=0.0, ge=0.0, le=500.0, description="neutral drive-line drag at the tyre")
    drive_line_drag_N_per_kmh: float = Field(
        default=0.0, ge=0.0, le=5.0, description="its rise with speed (oil shear in the gearbox), N per km/h")
    rolling_temperature_coefficient_per_K: float = Field(
        default=8.6e-3, ge=0.0, le=0.05,
        description="tyres' rolling resistance f_r(T) = f_r(20 degC) / (1 + k (T - 20 degC)); GTR 15's K0 by default")
    locked_differentials: list[Literal["front", "rear"]] = Field(
        default=[], description="axles whose differential is locked (both wheels one speed); open otherwise")

    @model_validator(mode="after")
    def _model_known(self) -> "Physical":
        from maneuver.sim.environment import ROLLING_MODELS

        if self.rolling_resistance != "constant" and self.rolling_resistance not in ROLLING_MODELS:
            raise ValueError(f"unknown rolling-resistance model '{self.rolling_resistance}'; known: constant, "
                             + ", ".join(ROLLING_MODELS))
        return self


class Vehicle(Strict):
    name: str = Field(min_length=1)
    source: str = ""
    mass: Mass
    road_load: TargetRoadLoad
    wheels: Wheels
    on_rollers: RoadLoadCoefficients = Field(
        description="the simulated car's own losses on the rollers in neutral (tyres, drive line)")
    dyno: "DynoSetting | None" = None
    powertrain: Powertrain | None = None
    brakes: Brakes | None = None
    physical: Physical | None = None
    driver: Driver = Driver()

    @property
    def effective_mass_kg(self) -> float:
        """MASS-1: m_eff = M + m_e; m_e the file's, else the larger of 3 % of M and the modelled
        rotating parts."""
        return self.mass.test_mass_kg + self.rotating_mass_kg

    @property
    def rotating_mass_kg(self) -> float:
        given = self.mass.rotating_mass_kg
        if given is not None:
            return given
        return max(ROTATING_SHARE_ESTIMATE * self.mass.test_mass_kg, sum(self.rotating_parts_kg().values()))

    def rotating_parts_kg(self) -> dict[str, float]:
        """MASS-1: the modelled parts that turn with the wheels in neutral, each as an equivalent mass
        at the tyre, I / r^2: the driven axle, an electric motor (I N^2 / r^2: it stays coupled), the
        other axle's wheels. A combustion engine and its gearbox input stand still in neutral."""
        r2 = self.wheels.radius_m ** 2
        parts = {"driven axle": self.wheels.driven_axle_inertia_kg_m2 / r2}
        pt = self.powertrain
        if pt is not None and pt.type == "electric":
            n = pt.ratios[0] * pt.final_drive
            parts["motor"] = pt.motor_inertia_kg_m2 * n * n / r2
        if self.physical is None or self.physical.driven_axle != "both":
            other = self.wheels.non_driven_axle_inertia_kg_m2
            parts["non-driven axle"] = (other if other is not None else self.wheels.driven_axle_inertia_kg_m2) / r2
        return parts

    def losses_on_rollers(self) -> Coefficients:
        """The car's own losses on the rollers at the test's tyre pressure (PHY-8): the tyres' part of
        F0, which is F0 less the drive line's constant drag, scales with the pressure factor."""
        c = self.on_rollers.coefficients()
        k = self.wheels.rolling_pressure_factor
        if k == 1.0:
            return c
        drag = self.physical.drive_line_drag_N if self.physical is not None else 0.0
        return Coefficients(drag + (c.f0_N - drag) * k, c.f1_N_per_kmh, c.f2_N_per_kmh2)

    def dyno_set(self) -> Coefficients:
        """Dyno set coefficients; without a [dyno] table the bench is set to the target itself."""
        if self.dyno is None:
            return self.road_load.coefficients()
        return Coefficients(self.dyno.set_f0_N, self.dyno.set_f1_N_per_kmh, self.dyno.set_f2_N_per_kmh2)

    @property
    def neutral_inertia_on_rollers_kg(self) -> float:
        """What turns with the driven wheels in neutral, as a mass at the tyre (MASS-1): the driven
        axle, and an electric motor, which stays coupled. Data-sheet values, not hidden truth."""
        parts = self.rotating_parts_kg()
        return parts["driven axle"] + parts.get("motor", 0.0)

    @property
    def gears(self) -> int:
        return self.powertrain.gears if self.powertrain else 0

    @property
    def drivable(self) -> bool:
        """Can the driver robot drive it (a powertrain and brakes)?"""
        return self.powertrain is not None and self.brakes is not None


class DynoSetting(Strict):
    set_f0_N: float = Field(ge=-3000.0, le=5000.0)
    set_f1_N_per_kmh: float = Field(default=0.0, ge=-20.0, le=20.0)
    set_f2_N_per_kmh2: float = Field(ge=-1.0, le=2.0)


Vehicle.model_rebuild()


def load_vehicle(path: str | Path) -> Vehicle:
    return tomlfile.load(path, Vehicle, "vehicle")
