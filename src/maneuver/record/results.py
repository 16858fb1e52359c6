"""Verdicts as facts: a criterion's result, a step's, a monitor's record and the run's result."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True)
class CriterionResult:
    name: str  # the check as the user wrote it
    kind: str  # signal | band_time | coefficient | trace_window | metric | prediction
    expected: str  # "< 135 km/h", "80 km/h +- 2 km/h", "|error| <= 5 %"
    expected_value: float | None
    actual: float | None
    unit: str
    time_s: float | None
    verdict: str  # passed | failed | not evaluated
    message: str
    step: str
    details: tuple = ()

    def as_dict(self) -> dict:
        out = {
            "name": self.name, "kind": self.kind, "step": self.step, "expected": self.expected,
            "expected_value": _r(self.expected_value), "actual": _r(self.actual), "unit": self.unit,
            "time_s": _r(self.time_s), "verdict": self.verdict, "message": self.message,
        }
        if self.details:
            out["details"] = list(self.details)
        return out


def _r(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return round(float(x), 6)


@dataclass
class StepResult:
    name: str
    verdict: str = "skipped"  # passed | failed | aborted | skipped
    start_s: float | None = None
    end_s: float | None = None
    message: str = ""
    criteria: list[CriterionResult] = field(default_factory=list)
    coastdowns: list[dict] = field(default_factory=list)
    statistics: dict | None = None
    traces: list[dict] = field(default_factory=list)
    shifts: dict | None = None
    procedures: dict = field(default_factory=dict)  # calibration, iterations, corrections, prediction
    energy: dict | None = None  # where the step's energy went (sim/energy.py's ledgers, kJ)
    stopped: bool = False  # a statement failed (a timeout, say): the run goes no further


@dataclass
class MonitorRecord:
    """A monitor of the sequence: its condition as written, its reaction, and how often it fired."""

    text: str
    reaction: str  # "stop" | "warn"
    line: int
    triggered: int = 0
    first_time_s: float | None = None


@dataclass
class RunResult:
    plan: object  # the checked plan that ran (maneuver.plan.Plan): what the reports describe
    verdict: str
    reason: str | None
    duration_s: float
    steps: list[StepResult]
    monitors: list[MonitorRecord]
    recording_rows: int
    noise: bool
    dyno_set: object = None  # the set coefficients at the end of the run (Coefficients)
    calibration: object = None  # the parasitic-loss calibration in use at the end (Coefficients)
    timing: dict | None = None  # a real-time pacer's lateness and overruns
    frames: dict | None = None  # a bus bench's frame counts
    calibrations: list = field(default_factory=list)  # parasitic-loss calibrations measured in the run
    not_written: list = field(default_factory=list)  # the run's files that could not be written, and why
    operator: list = field(default_factory=list)  # the operator's commands and what they did (a touched run)
    energy: dict | None = None  # where the run's energy went (sim/energy.py's ledgers, kJ)
