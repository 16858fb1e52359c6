"""The Plan: a checked sequence with everything it names resolved; what a run executes."""

from __future__ import annotations

from dataclasses import dataclass, field

from maneuver.model import sequence as m
from maneuver.params.bench import Bench as BenchParams
from maneuver.params.vehicle import Vehicle
from maneuver.sim.roadload import Coefficients


@dataclass(frozen=True)
class Plan:
    """A checked sequence with everything it names resolved; what the runner executes."""

    sequence: m.Sequence
    vehicle: Vehicle | None  # None: unloaded rollers ('vehicle none')
    vehicle_path: str
    bench: BenchParams
    bench_ref: str
    timestep_s: float
    record_hz: float
    seed: int
    physics_step_s: float
    road_load: str = "coefficients"  # or "physical" (docs/physics.md PHY)
    control: str = "speed"  # or "force": classic road-load simulation (docs/physics.md RLS-1)
    calibration: Coefficients | None = None  # a saved parasitic-loss calibration, replacing the bench file's
    cars: dict = field(default_factory=dict)  # 'change car' paths (as written) -> Vehicle
    calibration_path: str | None = None  # as written (header or command line)
    checked: bool = False  # made by check_model: a real bench runs nothing else
    variation: dict = field(default_factory=dict)  # the varied vehicle parameters of this run of a study
