"""What every setting of a `set` statement is: a frozen model node with its check and its effect.

A setting talks to the two sides through the two small interfaces below, and imports neither: the
checker (maneuver.plan) implements `CheckContext`, the run implements `SettingTarget`.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, Protocol

from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.model.benches import WHEELS, Layout
from maneuver.sim.environment import Environment

if TYPE_CHECKING:
    from maneuver.sim.road_profile import RoadProfile

#: the wheels a setting names -> their indices (model/benches.py WHEELS: front left, front right,
#: rear left, rear right)
WHEEL_GROUPS: dict[str, tuple[int, ...]] = {
    "all": (0, 1, 2, 3), "left": (0, 2), "right": (1, 3), "front": (0, 1), "rear": (2, 3),
    **{name: (i,) for i, name in enumerate(WHEELS)},
}
AXLES = ("all", "front", "rear")  # wheel groups a bench with a roller per axle can tell apart


class CheckContext(Protocol):
    """What a setting's check asks of the checker."""

    physical: bool  # the road load is simulated in physical form
    bench_name: str
    layout_name: str | None  # the bench file's layout as written (None: no bench file could be read)
    layout: Layout | None  # its rollers (None: no bench, or a layout no bench kind offers)
    capabilities: frozenset[str]  # the bench kind's (empty: not known)

    def error(self, span: Span, message: str, hint: str | None = None) -> None: ...

    def dim(self, q: m.Quantity | None, dimension: str, role: str) -> bool:
        """True when q has the dimension; else reports it."""

    def force_control(self, span: Span) -> None:
        """Reports why the bench cannot simulate the road in force control here, if it cannot."""

    def road_profile(self, name: str, span: Span) -> RoadProfile | None:
        """The road profile file the sequence names, or None after reporting why not."""


class SettingTarget(Protocol):
    """What a setting changes in a run."""

    env: Environment  # mutated in place
    test_mass_kg: float  # the plan's vehicle's test mass

    def added_mass(self, kg: float) -> None: ...

    def follow_road_profile(self, profile: RoadProfile) -> None: ...

    def set_road_control(self, force: bool) -> None: ...

    def hold_brakes(self, wheels: tuple[int, ...], pressure: float) -> None: ...

    def input_path(self, name: str) -> Path:
        """A file the sequence names, relative to its folder."""


class Setting:
    """Base of the settings: `what` names it in events.jsonl, `span` is the statement's."""

    __slots__ = ()
    what: ClassVar[str]
    span: Span

    def check(self, ctx: CheckContext) -> None:
        """Units and ranges, and whether the road load and the bench can do it."""

    def apply(self, target: SettingTarget) -> None:
        raise NotImplementedError

    def text(self) -> str:
        """The setting as the sequence writes it after `set`."""
        raise NotImplementedError


# ---- checks several settings share ----------------------------------------------------------------
def in_range(ctx: CheckContext, q: m.Quantity | None, dimension: str, low: float, high: float, name: str) -> None:
    """q (if given) has the dimension and lies in [low, high]."""
    if q is not None and ctx.dim(q, dimension, f"the {name}") and not low <= q.value <= high:
        ctx.error(q.span, f"the {name} {q.text} lies outside its physical range")


def needs_physical(ctx: CheckContext, setting: Setting) -> None:
    if not ctx.physical:
        ctx.error(setting.span, f"'set {setting.what}' changes the physical road load: the sequence needs "
                                "'road load physical'", "add the header line: road load physical")


def needs_rollers_for(ctx: CheckContext, setting: Setting, axles_only: bool) -> None:
    """A setting per wheel needs a roller under each wheel it tells apart: per axle (a 4x2 bench)
    when it names only axles, else per wheel (a 4x4 bench)."""
    if ctx.layout_name is None:
        return
    layout = ctx.layout
    single = layout is not None and not layout.per_axle
    per_axle_only = layout is not None and layout.per_axle and not layout.per_wheel
    if single or (per_axle_only and not axles_only):
        need = "independent left and right rollers (a 4x4 bench)" if not axles_only else "a roller per axle"
        ctx.error(setting.span, f"'set {setting.what}' needs a bench with {need}; '{ctx.bench_name}' is a "
                                f"{ctx.layout_name} bench")


def did_you_mean(name: str, known, what: str, cutoff: float = 0.5) -> str:
    """A hint for an unknown name: the closest known one, or the list of them."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=cutoff)
    return f"did you mean '{close[0]}'?" if close else f"{what}: " + ", ".join(known)
