"""Settings of the car on the rollers beyond one quantity: its rolling resistance, its brakes."""

from __future__ import annotations

from dataclasses import dataclass

from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.settings.base import (AXLES, WHEEL_GROUPS, CheckContext, Setting, SettingTarget, did_you_mean,
                                    in_range, needs_physical, needs_rollers_for)
from maneuver.sim.environment import ROLLING_MODELS


@dataclass(frozen=True, slots=True)
class RollingResistance(Setting):
    """`set rolling_resistance F_R|MODEL`: a constant coefficient, or a model of sim/environment.py."""

    what = "rolling_resistance"
    value: m.Quantity | str  # a coefficient, or a model's name
    value_span: Span  # the setting as written after 'set' (where an unknown model is shown)
    span: Span

    def check(self, ctx: CheckContext) -> None:
        x = self.value
        if isinstance(x, m.Quantity):
            if ctx.dim(x, "count", "a rolling-resistance coefficient") and not 0.0 < x.value <= 0.1:
                ctx.error(x.span, f"a rolling-resistance coefficient lies in (0, 0.1], got {x.text}")
        elif x not in ROLLING_MODELS:
            ctx.error(self.value_span, f"unknown rolling-resistance model '{x}'",
                      did_you_mean(x, ROLLING_MODELS, "models"))
        needs_physical(ctx, self)

    def apply(self, target: SettingTarget) -> None:
        target.env.rolling = self.value.value if isinstance(self.value, m.Quantity) else self.value

    def text(self) -> str:
        return f"rolling_resistance {self.value.text if isinstance(self.value, m.Quantity) else self.value}"


@dataclass(frozen=True, slots=True)
class Brake(Setting):
    """`set brake WHEELS P`: a pressure held on some wheels' brakes (a blocked wheel)."""

    what = "brake"
    wheels: str  # a key of WHEEL_GROUPS
    pressure: m.Quantity  # a ratio of the full pressure
    span: Span

    def check(self, ctx: CheckContext) -> None:
        in_range(ctx, self.pressure, "ratio", 0.0, 1.0, "brake")
        needs_rollers_for(ctx, self, axles_only=self.wheels in AXLES)
        if ctx.capabilities and "wheel_brakes" not in ctx.capabilities:
            ctx.error(self.span, f"'set brake' holds a pressure on some wheels' brakes: the bench "
                                 f"'{ctx.bench_name}' has no such actuator")

    def apply(self, target: SettingTarget) -> None:
        target.hold_brakes(WHEEL_GROUPS[self.wheels], self.pressure.value)

    def text(self) -> str:
        return f"brake {self.wheels} {self.pressure.text}"
