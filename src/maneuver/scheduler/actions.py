"""Executable statements with a lifecycle: start, update -> status, end (which always runs).

Actions read simulated time from the runner's clock and never call time.time(). They say what the
bench should do (motor to a speed, or simulate the road) through the runner's small control API;
the runner owns the loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

from maneuver.analysis.coastdown import band_edges
from maneuver.model import sequence as m
from maneuver.scheduler.conditions import compile_condition, describe

if TYPE_CHECKING:
    from maneuver.scheduler.runner import Runner

# Default timeouts, so every statement has one (docs/language.md, "Timeouts").
DEFAULT_MOTION_TIMEOUT_S = 1800.0
SPEED_REACHED_MPS = 0.2 / 3.6  # accelerate/hold count a speed as reached within 0.2 km/h


class Status(Enum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


def _text(span_source: str, node) -> str:
    line = span_source.splitlines()[node.span.line - 1] if span_source else ""
    return line.strip().split("#")[0].strip()


class Action:
    label = "action"
    timeout_s = DEFAULT_MOTION_TIMEOUT_S
    failure = ""

    def start(self, run: "Runner") -> None:
        pass

    def update(self, run: "Runner") -> Status:
        return Status.SUCCEEDED

    def end(self, run: "Runner", status: Status) -> None:
        pass

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s"


class Accelerate(Action):
    def __init__(self, node: m.Accelerate, label: str):
        self.node, self.label = node, label
        self.target = node.speed.value
        self.rate = node.rate.value if node.rate else None
        self.timeout_s = node.timeout.value if node.timeout else None

    def start(self, run: "Runner") -> None:
        rate = self.rate or run.bench.info.motoring_accel_mps2
        if self.timeout_s is None:
            self.timeout_s = 60.0 + 2.0 * abs(self.target - run.sig.speed_mps) / rate
        run.motor_to(self.target, rate)

    def update(self, run: "Runner") -> Status:
        v = run.sig.speed_mps
        return Status.SUCCEEDED if abs(v - self.target) <= SPEED_REACHED_MPS else Status.RUNNING

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s: {self.node.speed.text} not reached"


class Hold(Action):
    """Bring the rollers to the speed, then hold it for the duration (counted once reached)."""

    def __init__(self, node: m.Hold, label: str):
        self.node, self.label = node, label
        self.target = node.speed.value
        self.duration = node.duration.value
        self.timeout_s = node.timeout.value if node.timeout else None
        self._since: float | None = None

    def start(self, run: "Runner") -> None:
        rate = run.bench.info.motoring_accel_mps2
        if self.timeout_s is None:
            self.timeout_s = 60.0 + self.duration + 2.0 * abs(self.target - run.sig.speed_mps) / rate
        self._since = None
        run.motor_to(self.target, rate)

    def update(self, run: "Runner") -> Status:
        sig = run.sig
        if self._since is None:
            if abs(sig.speed_mps - self.target) <= SPEED_REACHED_MPS:
                self._since = sig.t_s
            return Status.RUNNING
        return Status.SUCCEEDED if sig.t_s - self._since >= self.duration - 1e-9 else Status.RUNNING


class Wait(Action):
    def __init__(self, node: m.Wait, label: str):
        self.node, self.label = node, label
        self.duration = node.duration.value
        self.timeout_s = self.duration + 1.0

    def update(self, run: "Runner") -> Status:
        return Status.SUCCEEDED if run.sig.step_time_s >= self.duration - 1e-9 else Status.RUNNING


class Shift(Action):
    def __init__(self, gear: int, label: str):
        self.gear, self.label = gear, label

    def start(self, run: "Runner") -> None:
        run.shift(self.gear)


class Coast(Action):
    """Let the car roll on the simulated road until the condition holds."""

    def __init__(self, node: m.Coast, label: str):
        self.node, self.label = node, label
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S
        self._until = None

    def start(self, run: "Runner") -> None:
        self._until = compile_condition(self.node.until, run.sig)
        run.simulate_road()

    def update(self, run: "Runner") -> Status:
        return Status.SUCCEEDED if self._until() else Status.RUNNING

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s waiting for {describe(self.node.until)}"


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


class Coastdown(Action):
    def __init__(self, node: m.Coastdown, label: str, index: int):
        self.node, self.label, self.index = node, label, index
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S
        width = node.band_width.value if node.band_width else 10.0 / 3.6
        self.edges = band_edges(node.v_start.value, node.v_end.value, width)
        self.thresholds = [self.edges[0][0]] + [lo for _, lo in self.edges]
        self.record: CoastdownRecord | None = None

    def start(self, run: "Runner") -> None:
        sig = run.sig
        self.record = CoastdownRecord(self.label, self.index, sig.t_s, self.edges,
                                      [None] * len(self.thresholds), self.node.fit_terms)
        self._i = 0
        self._v_prev = sig.speed_mps
        self._t_prev = sig.t_s
        if sig.speed_mps <= self.thresholds[0]:
            self.failure = (f"the coastdown must start above {self.node.v_start.text}; "
                            f"the speed is {sig.speed_mps * 3.6:.1f} km/h")
        run.simulate_road()

    def update(self, run: "Runner") -> Status:
        if self.failure:
            return Status.FAILED
        sig = run.sig
        v, t = sig.speed_mps, sig.t_s
        thr = self.thresholds
        i = self._i
        while i < len(thr) and v <= thr[i]:
            vp = self._v_prev
            # linear interpolation of the crossing between the last two control steps
            frac = (vp - thr[i]) / (vp - v) if vp > v else 1.0
            self.record.crossings_s[i] = self._t_prev + frac * (t - self._t_prev)
            i += 1
        self._i = i
        self._v_prev, self._t_prev = v, t
        return Status.SUCCEEDED if i == len(thr) else Status.RUNNING

    def end(self, run: "Runner", status: Status) -> None:
        rec = self.record
        if rec is None:
            return
        rec.end_s = run.sig.t_s
        rec.complete = status is Status.SUCCEEDED
        c = rec.crossings_s
        rec.band_times_s = [(c[j + 1] - c[j]) if c[j] is not None and c[j + 1] is not None else None
                            for j in range(len(rec.edges))]
        run.step_coastdowns.append(rec)

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s before the speed fell below {self.node.v_end.text}"


def build(node, source: str, counter: list[int]) -> Action:
    label = _text(source, node)
    if isinstance(node, m.Accelerate):
        return Accelerate(node, label)
    if isinstance(node, m.Hold):
        return Hold(node, label)
    if isinstance(node, m.Wait):
        return Wait(node, label)
    if isinstance(node, m.ShiftNeutral):
        return Shift(0, label)
    if isinstance(node, m.ShiftGear):
        return Shift(node.gear, label)
    if isinstance(node, m.Coast):
        return Coast(node, label)
    if isinstance(node, m.Coastdown):
        counter[0] += 1
        return Coastdown(node, label, counter[0])
    raise TypeError(f"no action for {type(node).__name__}")
