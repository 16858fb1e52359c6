"""Settings of one quantity in a physical range: the air, the grade and the vehicle's parameters."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.settings.base import CheckContext, Setting, SettingTarget, in_range, needs_physical


@dataclass(frozen=True, slots=True)
class Scalar(Setting):
    """`set WHAT VALUE`: one quantity of `dimension` between `low` and `high` (SI)."""

    value: m.Quantity
    span: Span
    dimension: ClassVar[str]
    low: ClassVar[float]
    high: ClassVar[float]
    physical_only: ClassVar[bool] = True  # it acts only on a road load in physical form

    def check(self, ctx: CheckContext) -> None:
        in_range(ctx, self.value, self.dimension, self.low, self.high, self.what.replace("_", " "))
        if self.physical_only:
            needs_physical(ctx, self)

    def text(self) -> str:
        return f"{self.what} {self.value.text}"


@dataclass(frozen=True, slots=True)
class Grade(Scalar):
    what = "grade"
    dimension, low, high = "ratio", -0.3, 0.3

    def apply(self, target: SettingTarget) -> None:
        target.env.grade = self.value.value


@dataclass(frozen=True, slots=True)
class Temperature(Scalar):
    what = "temperature"
    dimension, low, high = "temperature", 223.15, 333.15

    def apply(self, target: SettingTarget) -> None:
        target.env.temperature_K = self.value.value


@dataclass(frozen=True, slots=True)
class Pressure(Scalar):
    what = "pressure"
    dimension, low, high = "pressure", 50e3, 120e3

    def apply(self, target: SettingTarget) -> None:
        target.env.pressure_Pa = self.value.value


@dataclass(frozen=True, slots=True)
class Cd(Scalar):
    """The drag coefficient, in place of the vehicle file's."""

    what = "cd"
    dimension, low, high = "count", 0.05, 2.0

    def apply(self, target: SettingTarget) -> None:
        target.env.cd = self.value.value


@dataclass(frozen=True, slots=True)
class FrontalArea(Scalar):
    what = "frontal_area"
    dimension, low, high = "area", 0.5, 15.0

    def apply(self, target: SettingTarget) -> None:
        target.env.frontal_area_m2 = self.value.value


@dataclass(frozen=True, slots=True)
class Mass(Scalar):
    """The vehicle's test mass, in place of the vehicle file's: more (or less) for the road to move."""

    what = "mass"
    dimension, low, high = "mass", 100.0, 60000.0
    physical_only = False

    def apply(self, target: SettingTarget) -> None:
        target.env.mass_kg = self.value.value
        _added_mass(target)


@dataclass(frozen=True, slots=True)
class Trailer(Scalar):
    """A trailer's mass, added to the vehicle's."""

    what = "trailer"
    dimension, low, high = "mass", 0.0, 20000.0
    physical_only = False

    def apply(self, target: SettingTarget) -> None:
        target.env.trailer_kg = self.value.value
        _added_mass(target)


def _added_mass(target: SettingTarget) -> None:
    """The mass the road equation moves beyond the vehicle file's test mass."""
    env, m0 = target.env, target.test_mass_kg
    target.added_mass((env.mass_kg if env.mass_kg is not None else m0) - m0 + env.trailer_kg)
