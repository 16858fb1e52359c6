"""The bench contract: what every bench adapter (virtual, CAN, ...) provides.

A bench is driven, it never drives: the runner calls ``step`` once per control period with a
roller speed set point and its acceleration, then reads the measurements from attributes (no
allocation per step). A bench is a context manager; ``close()`` is safe to call twice and leaves
the rollers at rest.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, replace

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
    capabilities: frozenset[str]


class Bench(ABC):
    info: BenchInfo
    #: measurements, valid after open() and after every step()
    speed_mps: float = 0.0  # encoder: roller surface speed
    load_cell_N: float = 0.0  # machine force, positive when braking the roller
    distance_m: float = 0.0
    faulted: str | None = None  # why the adapter lost the bench; then only emergency_stop() and close()

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def step(self, set_speed_mps: float, set_accel_mps2: float) -> None:
        """Advance one control period with this set point."""

    def step_force(self, brake_force_N: float) -> None:
        """Advance one control period in force control: the machine brakes the roller with this force
        (negative drives it). Benches with the 'force_control' capability implement it."""
        raise NotImplementedError(f"the bench '{self.info.name}' has no force control")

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

    @abstractmethod
    def close(self) -> None:
        """Bring the rollers to rest and release the hardware. Safe to call twice."""

    def __enter__(self) -> "Bench":
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()
