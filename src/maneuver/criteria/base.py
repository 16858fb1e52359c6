"""What a judge is given and what it gives back (criteria/__init__.py's table)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class JudgeContext:
    """What a judge may know besides the step's measurements."""

    vehicle: object  # the plan's vehicle (maneuver.params.vehicle.Vehicle), or None: unloaded rollers
    seed: int  # the run's seed (a step's Monte Carlo statistics draw from it)
    results: dict  # step name -> StepResult of the steps run so far (a prediction reads earlier steps)
    car_of_step: dict  # step name -> the Vehicle on the rollers in it


@dataclass
class Judgement:
    """A judge's verdicts on one step, and what it adds to the step's result."""

    criteria: list = field(default_factory=list)  # CriterionResult, in the order they are reported
    fields: dict = field(default_factory=dict)  # StepResult attributes it fills (coastdowns, traces, ...)
    procedures: dict = field(default_factory=dict)  # entries of StepResult.procedures (prediction, ...)
