"""Benches described as data: how a layout's rollers carry the wheels, and what each kind of bench
adapter can do. The checker reads this table and never imports an adapter; each adapter declares
its kind (`KIND`) and the contract tests hold it to it (tests/test_bench_contract.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points

from maneuver.errors import PluginNotFound

WHEELS = ("front_left", "front_right", "rear_left", "rear_right")  # wheel indices 0..3


@dataclass(frozen=True, slots=True)
class Layout:
    """How the rollers stand under the wheels: `groups[j]` are the wheels roller j carries."""

    name: str
    groups: tuple[tuple[int, ...], ...]

    @property
    def rollers(self) -> int:
        return len(self.groups)

    @property
    def per_wheel(self) -> bool:
        """One roller under each wheel: left and right, front and rear apart (a 4x4 bench)."""
        return self.rollers == 4

    @property
    def per_axle(self) -> bool:
        """More than one roller: the road is simulated per wheel, in physical form."""
        return self.rollers > 1


LAYOUTS: dict[str, Layout] = {
    "2wd_single_axle": Layout("2wd_single_axle", ((0, 1, 2, 3),)),  # one roller: the driven axle
    "4x4": Layout("4x4", ((0,), (1,), (2,), (3,))),
    "4x2": Layout("4x2", ((0, 1), (2, 3))),  # one roller per axle, left and right coupled
}


@dataclass(frozen=True, slots=True)
class BenchKind:
    """One kind of bench adapter (the `kind` of a bench file).

    capabilities: speed_control, force_control (BENCH-6), driver_robot (the robot reaches the car's
    actuators), change_car (another car can be put on the rollers during a run), wheel_brakes (a
    pressure held on chosen wheels' brakes), real_time (a real bench: paced, and runs only a
    checked plan)."""

    name: str
    layouts: frozenset[str]
    capabilities: frozenset[str]

    @property
    def real_time(self) -> bool:
        return "real_time" in self.capabilities


BENCH_KINDS: dict[str, BenchKind] = {k.name: k for k in (
    BenchKind("virtual", frozenset({"2wd_single_axle"}),
              frozenset({"speed_control", "force_control", "driver_robot", "change_car"})),
    BenchKind("virtual_multi", frozenset({"4x4", "4x2"}),
              frozenset({"speed_control", "driver_robot", "wheel_brakes"})),
    BenchKind("can", frozenset({"2wd_single_axle", "4x4", "4x2"}),
              frozenset({"speed_control", "force_control", "real_time", "driver_robot", "wheel_brakes"})),
)}


def bench_kind(name: str) -> BenchKind:
    """A shipped kind, or one a third party adds with an entry point in the group `maneuver.benches`
    (its adapter class carries a `KIND`). An unknown name lists the known ones."""
    kind = BENCH_KINDS.get(name)
    if kind is not None:
        return kind
    for ep in entry_points(group="maneuver.benches"):
        if ep.name == name:
            return ep.load().KIND
    known = sorted(set(BENCH_KINDS) | {ep.name for ep in entry_points(group="maneuver.benches")})
    raise PluginNotFound(f"unknown bench kind '{name}'; known kinds: {', '.join(known)}")
