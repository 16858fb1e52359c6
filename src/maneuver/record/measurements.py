"""What a step's statements measured, as plain records: coastdowns, driven traces and shifts."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class CoastdownRecord:
    """What one coastdown measured: the band edges and when the speed crossed each of them."""

    label: str
    index: int
    start_s: float
    edges: list[tuple[float, float]]
    crossings_s: list[float | None]
    fit_terms: tuple[str, ...]
    end_s: float = math.nan
    complete: bool = False
    band_times_s: list[float | None] = field(default_factory=list)
    temperature_K: float = 293.15  # the simulated ambient during the coastdown (for corrections)
    pressure_Pa: float = 101325.0
    superseded: bool = False  # the dyno setting changed after it: it no longer describes the bench
    # (target band times, fit or None), computed once by criteria.coastdown.evaluate: the step's
    # figures after each coastdown and the step's judgement at its end read the same
    evaluation: tuple | None = field(default=None, repr=False)


@dataclass
class TraceRecord:
    """A driven trace at 10 Hz beside its target, for the trace checks."""

    label: str
    cycle: str
    start_s: float
    t: list[float] = field(default_factory=list)
    target: list[float] = field(default_factory=list)
    driven: list[float] = field(default_factory=list)
    full_pedal: list[bool] = field(default_factory=list)
    complete: bool = False
    segments: list[tuple[str, float, float]] = field(default_factory=list)  # phases or repetitions


@dataclass
class ShiftRecord:
    index: int
    gear_from: int
    gear_to: int
    t_request_s: float = math.nan
    shift_time_s: float = math.nan
    speed_start_kmh: float = math.nan  # the set conditions: when the pedal is applied, after the settle second
    engine_rpm_start: float = math.nan
    speed_before_kmh: float = math.nan
    speed_after_kmh: float = math.nan
    engine_rpm_before: float = math.nan
    engine_rpm_after: float = math.nan
    peak_jerk_mps3: float = 0.0
    complete: bool = False

    def as_dict(self) -> dict:
        return {k: (round(v, 6) if isinstance(v, float) and v == v else (None if isinstance(v, float) else v))
                for k, v in self.__dict__.items()}


@dataclass
class StepMeasurements:
    """Everything a step's statements measured, handed to the judges at the step's end."""

    coastdowns: list[CoastdownRecord] = field(default_factory=list)
    traces: list[TraceRecord] = field(default_factory=list)
    shifts: list[ShiftRecord] = field(default_factory=list)
    windows: list = field(default_factory=list)  # (SignalCheck, WindowStats) of the step's signal checks
    elapsed_s: float = 0.0  # how long the step ran
    cut_short: str | None = None  # why the step ended before its statements did (a stop, a failed statement)
