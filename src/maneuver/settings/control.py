"""How the bench simulates the road: in speed control (the vehicle in the loop) or in force control."""

from __future__ import annotations

from dataclasses import dataclass

from maneuver.errors import Span
from maneuver.settings.base import CheckContext, Setting, SettingTarget


@dataclass(frozen=True, slots=True)
class ControlMode(Setting):
    """`set control speed|force`: from here on (docs/physics.md RLS-1 for force control)."""

    what = "control"
    mode: str  # "speed" | "force"
    span: Span

    def check(self, ctx: CheckContext) -> None:
        if self.mode == "force":
            ctx.force_control(self.span)

    def apply(self, target: SettingTarget) -> None:
        target.set_road_control(self.mode == "force")

    def text(self) -> str:
        return f"control {self.mode}"
