"""The display's view of a run: immutable, published a few times per simulated second."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Snapshot:
    """An immutable view of the run for displays; they never read the runner itself."""

    t_s: float
    step: str
    statement: str
    speed_kmh: float
    set_speed_kmh: float
    force_N: float
    gear: int
    target_speed_kmh: float = 0.0
    pedal_pct: float = 0.0
    brake_pct: float = 0.0
    engine_rpm: float = 0.0
    rollers_kmh: tuple = ()  # a per-wheel bench's rollers
    slips: tuple = ()  # and its wheels' slip
    steps: tuple = ()  # ((name, state), ...): pending, running, passed, failed, aborted, skipped
    criteria: tuple = ()  # decided so far: ((step, name, expected, actual, verdict), ...)
    monitors: tuple = ()  # ((condition, times triggered), ...)
    step_elapsed_s: float = 0.0
    step_timeout_s: float | None = None
    operator: str = ""  # the operator's console: "held", or a question waiting for an answer
