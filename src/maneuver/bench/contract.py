"""The bench contract: everything the runner uses of a bench adapter (virtual, CAN, ...).

A bench is driven, it never drives: the runner calls one of the `step` methods once per control
period, then reads the measurements from attributes (no allocation per step). What an adapter can
do is its KIND (maneuver/model/benches.py: capabilities, layouts), which the checker reads without
importing the adapter; an optional capability is a method here that the adapter overrides, and
that refuses clearly where it does not. A bench is a context manager; ``close()`` is safe to call
twice and leaves the rollers at rest. tests/test_bench_contract.py runs one suite on every adapter.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, replace

from maneuver.errors import BenchInitError
from maneuver.model.benches import LAYOUTS, BenchKind, Layout
from maneuver.sim.roadload import Coefficients


@dataclass(frozen=True, slots=True)
class BenchInfo:
    """What the bench knows about itself: the only bench facts the rest of maneuver may use."""

    name: str
    layout: str
    rollers: int
    roller_mass_kg: float  # I_R / R^2, from the bench's data
    calibration: Coefficients  # calibrated parasitic loss F_p,cal(v)
    force_limit_N: float
    speed_limit_mps: float
    motoring_accel_mps2: float
    stop_decel_mps2: float


def bench_info(params) -> BenchInfo:
    """A bench file's (params/bench.py) facts as the bench reports them."""
    return BenchInfo(
        name=params.name, layout=params.layout, rollers=LAYOUTS[params.layout].rollers,
        roller_mass_kg=params.roller_mass_kg, calibration=params.calibration.coefficients(),
        force_limit_N=params.machine.force_limit_N, speed_limit_mps=params.machine.speed_limit_kmh / 3.6,
        motoring_accel_mps2=params.machine.motoring_accel_mps2, stop_decel_mps2=params.machine.stop_decel_mps2)


class Bench(ABC):
    KIND: BenchKind  # what this adapter is and can do (model/benches.py)
    info: BenchInfo
    layout: Layout  # how its rollers stand under the wheels
    # measurements, valid after open() and after every step()
    speed_mps: float = 0.0  # encoder: roller surface speed (the mean of the rollers)
    load_cell_N: float = 0.0  # machine force, positive when braking the roller (the rollers' sum)
    distance_m: float = 0.0
    speeds: list[float]  # per roller, encoder (one control step late)
    cells: list[float]  # per roller, load cell
    force_saturated: bool = False  # the machine was at its force limit in the last period
    saturated_steps: int = 0  # control periods at the force limit since the bench was opened
    faulted: str | None = None  # why the adapter lost the bench; then only emergency_stop() and close()
    frames: dict | None = None  # a bus bench's frame counts (sent, received, unknown)
    # per roller, the set acceleration that was in force while the last measurement was taken
    # (XIL-1), where the bench says which command that was (a bus bench: CmdCounter); None: the
    # last one sent, as on a bench that steps each command and then measures
    accels_in_force: list[float] | None = None

    groups: tuple[tuple[int, ...], ...]  # the wheels each roller carries (0 fl, 1 fr, 2 rl, 3 rr)
    roller_of: tuple[int, ...]  # the roller under each wheel

    def _layout(self, params) -> None:
        """The layout of a bench file, which this adapter must offer."""
        if params.layout not in self.KIND.layouts:
            raise BenchInitError(f"the {self.KIND.name} bench has no layout '{params.layout}'")
        self.layout = layout = LAYOUTS[params.layout]
        self.groups = layout.groups
        self.roller_of = tuple(next(j for j, g in enumerate(layout.groups) if i in g) for i in range(4))

    @property
    def vehicle(self):
        """The car's actuators and readings as the driver robot reaches them, or None."""
        return None

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def step(self, set_speed_mps: float, set_accel_mps2: float) -> None:
        """Advance one control period with this set point (every roller the same)."""

    def step_each(self, set_speeds: list[float], set_accels: list[float]) -> None:
        """Advance one control period, each roller its own set point (the per-wheel road model of a
        4x4 or 4x2 bench, which must implement it); one roller has one set point."""
        if self.layout.rollers != 1:
            raise NotImplementedError(f"{type(self).__name__} must step its {self.layout.rollers} rollers each")
        self.step(set_speeds[0], set_accels[0])

    def step_force(self, brake_force_N: float) -> None:
        """Advance one control period in force control: the machine brakes the roller with this force
        (negative drives it). Benches with the 'force_control' capability implement it."""
        raise BenchInitError(f"the bench '{self.info.name}' has no force control")

    def emergency_stop(self) -> bool:
        """Ask the bench for its emergency stop; -> True if the bench now brings its rollers to rest
        by itself. A virtual bench has none: the runner ramps it down."""
        return False

    def set_calibration(self, calibration: Coefficients) -> None:
        """A new parasitic-loss calibration F_p,cal(v), from a calibration run."""
        self.info = replace(self.info, calibration=calibration)

    @abstractmethod
    def set_gear(self, gear: int) -> None:
        """The gear actuator of the car on the rollers (0 = neutral)."""

    def mount(self, car) -> None:
        """Another car on the rollers, at rest ('change car'): the capability 'change_car'."""
        raise BenchInitError(f"the bench '{self.info.name}' cannot change the car during a run")

    @abstractmethod
    def close(self) -> None:
        """Bring the rollers to rest and release the hardware. Safe to call twice."""

    def __enter__(self) -> "Bench":
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()
