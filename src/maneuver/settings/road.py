"""Settings of the road: wind, bends, the surface under each wheel, a road profile along the distance."""

from __future__ import annotations

from dataclasses import dataclass

from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.settings.base import (AXLES, WHEEL_GROUPS, CheckContext, Setting, SettingTarget, did_you_mean,
                                    in_range, needs_physical, needs_rollers_for)
from maneuver.sim import road_profile
from maneuver.sim.tyre import SURFACES, Surface


@dataclass(frozen=True, slots=True)
class Wind(Setting):
    """`set wind V [from ANGLE]`: 0 rad is a head wind."""

    what = "wind"
    speed: m.Quantity
    direction: m.Quantity | None
    span: Span

    def check(self, ctx: CheckContext) -> None:
        in_range(ctx, self.speed, "speed", 0.0, 60.0, "wind")
        in_range(ctx, self.direction, "angle", -7.0, 7.0, "wind")
        needs_physical(ctx, self)

    def apply(self, target: SettingTarget) -> None:
        target.env.wind_mps = self.speed.value
        target.env.wind_from_rad = self.direction.value if self.direction is not None else 0.0

    def text(self) -> str:
        return f"wind {self.speed.text}" + (f" from {self.direction.text}" if self.direction is not None else "")


@dataclass(frozen=True, slots=True)
class Bend(Setting):
    """`set bend R left|right`: the rollers of a 4x4 bench turn at the bend's kinematic ratios."""

    what = "bend"
    radius: m.Quantity
    side: str  # "left" | "right"
    span: Span

    def check(self, ctx: CheckContext) -> None:
        in_range(ctx, self.radius, "length", 5.0, 100000.0, "bend")
        needs_physical(ctx, self)
        needs_rollers_for(ctx, self, axles_only=False)

    def apply(self, target: SettingTarget) -> None:
        target.env.bend_radius_m, target.env.bend_left = self.radius.value, self.side == "left"

    def text(self) -> str:
        return f"bend {self.radius.text} {self.side}"


@dataclass(frozen=True, slots=True)
class Straight(Setting):
    """`set straight`: the end of a bend."""

    what = "straight"
    span: Span

    def apply(self, target: SettingTarget) -> None:
        target.env.bend_radius_m = 0.0

    def text(self) -> str:
        return "straight"


@dataclass(frozen=True, slots=True)
class TyreLaw:
    """The tyre law's coefficients as written: c4 in s/m and c5 in kN^-2 when given (plain numbers)."""

    c1: m.Quantity
    c2: m.Quantity
    c3: m.Quantity
    c4: m.Quantity | None
    c5: m.Quantity | None

    def coefficients(self) -> tuple[m.Quantity | None, ...]:
        return (self.c1, self.c2, self.c3, self.c4, self.c5)

    def surface(self) -> Surface:
        given = (("c4_s_per_m", self.c4), ("c5_per_kN2", self.c5))  # c5 may come without c4
        return Surface(self.c1.value, self.c2.value, self.c3.value,
                       **{k: q.value for k, q in given if q is not None})

    def text(self) -> str:
        return " ".join(f"c{k} {q.text}" for k, q in enumerate(self.coefficients(), start=1) if q is not None)


@dataclass(frozen=True, slots=True)
class SurfacePart:
    """One part of `set surface`: some wheels on a named surface or on a tyre law of their own."""

    wheels: str  # a key of WHEEL_GROUPS
    surface: str | TyreLaw
    span: Span


@dataclass(frozen=True, slots=True)
class RoadSurface(Setting):
    """`set surface [WHEELS] NAME, ...`: the road surface under some wheels."""

    what = "surface"
    parts: tuple[SurfacePart, ...]
    span: Span

    def check(self, ctx: CheckContext) -> None:
        needs_rollers_for(ctx, self, axles_only=all(p.wheels in AXLES for p in self.parts))
        for part in self.parts:
            law = part.surface
            if isinstance(law, TyreLaw):
                for q in law.coefficients():
                    if q is not None:
                        ctx.dim(q, "count", "a tyre-law coefficient")
                if law.c1.value <= 0.0 or law.c2.value <= 0.0 or law.c3.value < 0.0:
                    ctx.error(part.span, "the tyre law needs c1 > 0, c2 > 0 and c3 >= 0")
                # a negative decay would grow without bound with speed or load (TY-1)
                for name, q in (("c4", law.c4), ("c5", law.c5)):
                    if q is not None and q.value < 0.0:
                        ctx.error(q.span, f"the tyre law needs {name} >= 0 (a decay with speed or load)")
            elif law not in SURFACES:
                ctx.error(part.span, f"unknown road surface '{law}'", did_you_mean(law, SURFACES, "surfaces"))

    def apply(self, target: SettingTarget) -> None:
        for part in self.parts:
            surface = part.surface.surface() if isinstance(part.surface, TyreLaw) else part.surface
            for i in WHEEL_GROUPS[part.wheels]:
                target.env.surface[i] = surface

    def text(self) -> str:
        # the parts are written without the commas between them (as events.jsonl has always had them)
        return "surface " + " ".join(
            f"{p.wheels} {p.surface.text() if isinstance(p.surface, TyreLaw) else p.surface}" for p in self.parts)


@dataclass(frozen=True, slots=True)
class RoadProfileFile(Setting):
    """`set road profile "FILE"`: from here on, the road changes with the distance driven."""

    what = "road_profile"
    path: str  # as written, relative to the sequence's folder
    path_span: Span
    span: Span

    def check(self, ctx: CheckContext) -> None:
        prof = ctx.road_profile(self.path, self.path_span)
        if prof is None:
            return
        layout = ctx.layout
        if prof.grade is not None and not ctx.physical:
            ctx.error(self.span, "a road profile with grades needs 'road load physical'", "add: road load physical")
        if prof.bend_radius_m is not None and any(prof.bend_radius_m) and not (layout and layout.per_wheel):
            ctx.error(self.span, f"a road profile with bends needs a 4x4 bench; '{ctx.bench_name}' is a "
                                 f"{ctx.layout_name} bench")
        if prof.surface is not None and layout is not None and not layout.per_axle:
            ctx.error(self.span, "a road profile with surfaces needs a 4x2 or 4x4 bench")

    def apply(self, target: SettingTarget) -> None:
        target.follow_road_profile(road_profile.load(target.input_path(self.path)))

    def text(self) -> str:
        return f'road profile "{self.path}"'
