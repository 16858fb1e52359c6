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

from pathlib import Path

from maneuver import cycles
from maneuver.analysis import coastdown as cd
from maneuver.analysis.coastdown import band_edges
from maneuver.driver.robot import Reference, reference_from_trace
from maneuver.model import sequence as m
from maneuver.scheduler.conditions import compile_condition, describe
from maneuver.sim.powertrain import road_speed_at

if TYPE_CHECKING:
    from maneuver.scheduler.runner import Runner

# Default timeouts, so every statement has one (docs/language.md, "Timeouts").
DEFAULT_MOTION_TIMEOUT_S = 1800.0
SPEED_REACHED_MPS = 0.2 / 3.6  # accelerate/hold count a speed as reached within 0.2 km/h
REF_STEP_S = 0.1  # the driver's references are sampled at 10 Hz
JERK_STEP_S = 0.01  # jerk is differentiated on a 100 Hz grid


class Status(Enum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    MET = "met"  # a body ended early: its `repeat until` condition holds


def _text(span_source: str, node) -> str:
    """The statement as written, comments dropped and continuation lines joined."""
    lines = span_source.splitlines() if span_source else []
    i = node.span.line - 1
    parts = []
    while 0 <= i < len(lines):
        part = lines[i].split("#")[0].strip()
        if part.endswith("\\"):
            parts.append(part[:-1].strip())
            i += 1
            continue
        parts.append(part)
        break
    return " ".join(p for p in parts if p)


class Action:
    label = "action"
    timeout_s = DEFAULT_MOTION_TIMEOUT_S
    failure = ""

    def start(self, run: "Runner") -> None:
        pass

    def update(self, run: "Runner") -> Status:
        """An instant action: done, or failed if start() said why."""
        return Status.FAILED if self.failure else Status.SUCCEEDED

    def end(self, run: "Runner", status: Status) -> None:
        pass

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s"


def go_to_speed(run: "Runner", target: float, rate: float, hold_s: float) -> None:
    """The robot drives there when it can (in gear); in neutral the bench motors the car there."""
    if run.driver_can_drive():
        run.drive(ramp_reference(run.sig.speed_mps, target, rate, hold_s))
    else:
        run.motor_to(target, rate)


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
        go_to_speed(run, self.target, rate, 0.0)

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
        go_to_speed(run, self.target, rate, self.timeout_s)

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
    def __init__(self, gear: int | None, label: str):
        self.gear, self.label = gear, label  # None: automatic gear choice

    def start(self, run: "Runner") -> None:
        run.shift(self.gear)


class SetEnv(Action):
    """Change the environment or a vehicle parameter at once (zero time)."""

    def __init__(self, node: m.SetEnv, label: str):
        self.node, self.label = node, label

    def start(self, run: "Runner") -> None:
        run.apply_setting(self.node)


class WhenSet(Action):
    """Watch a condition for the rest of the step; the first time it holds, apply the setting."""

    def __init__(self, node: m.WhenSet, label: str):
        self.node, self.label = node, label

    def start(self, run: "Runner") -> None:
        run.watch(compile_condition(self.node.condition, run.sig), self.node.setting, describe(self.node.condition))


class DecelerateWith(Action):
    def __init__(self, node: m.DecelerateWith, label: str):
        self.means, self.label = node.means, label

    def start(self, run: "Runner") -> None:
        run.driver.decelerate_with = self.means


class Coast(Action):
    """Let the car roll on the simulated road until the condition holds."""

    def __init__(self, node: m.Coast, label: str):
        self.node, self.label = node, label
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S
        self._until = None

    def start(self, run: "Runner") -> None:
        self._until = compile_condition(self.node.until, run.sig)
        run.coast()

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
    temperature_K: float = 293.15  # the simulated ambient during the coastdown (for corrections)
    pressure_Pa: float = 101325.0
    superseded: bool = False  # the dyno setting changed after it: it no longer describes the bench
    _evaluated: tuple | None = field(default=None, repr=False)

    def evaluated(self, target, mass_kg: float):
        """-> (target band times, fit or None), computed once: the step's figures after each
        coastdown and the step's judgement at its end read the same."""
        if self._evaluated is None:
            tt = cd.target_band_times(target, mass_kg, self.edges)
            measured = [(e, t) for e, t in zip(self.edges, self.band_times_s) if t is not None]
            fit = cd.fit_coefficients([e for e, _ in measured], [t for _, t in measured], mass_kg,
                                      self.fit_terms) if len(measured) >= len(self.fit_terms) else None
            self._evaluated = (tt, fit)
        return self._evaluated


class BandTimer:
    """When the falling speed crosses each band edge, interpolated linearly between control steps."""

    def __init__(self, edges: list[tuple[float, float]]):
        self.edges = edges
        self.thresholds = [edges[0][0]] + [lo for _, lo in edges]
        self.crossings: list[float | None] = [None] * len(self.thresholds)
        self.i = 0

    def start(self, v: float, t: float) -> None:
        self.crossings = [None] * len(self.thresholds)
        self.i = 0
        self._v_prev, self._t_prev = v, t

    def observe(self, v: float, t: float) -> bool:
        """-> True once the last edge is crossed."""
        thr = self.thresholds
        i = self.i
        while i < len(thr) and v <= thr[i]:
            vp = self._v_prev
            frac = (vp - thr[i]) / (vp - v) if vp > v else 1.0
            self.crossings[i] = self._t_prev + frac * (t - self._t_prev)
            i += 1
        self.i = i
        self._v_prev, self._t_prev = v, t
        return i == len(thr)

    def band_times(self) -> list[float | None]:
        c = self.crossings
        return [(c[j + 1] - c[j]) if c[j] is not None and c[j + 1] is not None else None
                for j in range(len(self.edges))]


class Coastdown(Action):
    def __init__(self, node: m.Coastdown, label: str, index: int):
        self.node, self.label, self.index = node, label, index
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S
        width = node.band_width.value if node.band_width else 10.0 / 3.6
        self.timer = BandTimer(band_edges(node.v_start.value, node.v_end.value, width))
        self.record: CoastdownRecord | None = None

    def start(self, run: "Runner") -> None:
        sig = run.sig
        self.timer.start(sig.speed_mps, sig.t_s)
        self.record = CoastdownRecord(self.label, self.index, sig.t_s, self.timer.edges, self.timer.crossings,
                                      self.node.fit_terms, temperature_K=run.env.temperature_K,
                                      pressure_Pa=run.env.pressure_Pa)
        if sig.speed_mps <= self.timer.thresholds[0]:
            self.failure = (f"the coastdown must start above {self.node.v_start.text}; "
                            f"the speed is {sig.speed_mps * 3.6:.1f} km/h")
        run.coast()

    def update(self, run: "Runner") -> Status:
        if self.failure:
            return Status.FAILED
        sig = run.sig
        return Status.SUCCEEDED if self.timer.observe(sig.speed_mps, sig.t_s) else Status.RUNNING

    def end(self, run: "Runner", status: Status) -> None:
        rec = self.record
        if rec is None:
            return
        rec.end_s = run.sig.t_s
        rec.complete = status is Status.SUCCEEDED
        rec.band_times_s = self.timer.band_times()
        run.coastdown_done(rec)

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s before the speed fell below {self.node.v_end.text}"


def ramp_reference(v0: float, v1: float, rate: float, hold_s: float) -> Reference:
    """A reference from v0 to v1 at `rate`, then v1 for `hold_s` (and beyond)."""
    n_ramp = max(1, int(abs(v1 - v0) / (rate * REF_STEP_S)) + 1)
    ramp = [v0 + (v1 - v0) * min(1.0, i / n_ramp) for i in range(n_ramp + 1)]
    return Reference(ramp + [v1] * (int(hold_s / REF_STEP_S) + 2), REF_STEP_S)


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


class DriveCycle(Action):
    """The robot drives a speed trace; the driven and target speeds are kept at 10 Hz."""

    def __init__(self, node: m.DriveCycle, label: str, base: Path):
        self.node, self.label = node, label
        trace = load_trace(node, base)
        self.trace = trace
        self.duration = trace.duration_s
        self.timeout_s = node.timeout.value if node.timeout else self.duration + 60.0
        self.ref = reference_from_trace(trace.time_s, trace.speed_mps, trace.gear, REF_STEP_S)

    def start(self, run: "Runner") -> None:
        self.record = TraceRecord(self.label, self.trace.name, run.sig.t_s, segments=self.segments())
        self._t0 = run.sig.t_s
        self._next = 0  # index of the next 10 Hz grid point
        self._prev = (0.0, run.sig.speed_mps)
        run.drive(self.ref)

    def update(self, run: "Runner") -> Status:
        """Sample the driven speed on the trace's exact 10 Hz grid, interpolating between steps."""
        sig = run.sig
        tr = sig.t_s - self._t0
        t_prev, v_prev = self._prev
        rec = self.record
        while self._next * REF_STEP_S <= tr + 1e-9:
            tg = self._next * REF_STEP_S
            f = (tg - t_prev) / (tr - t_prev) if tr > t_prev else 1.0
            rec.t.append(tg)
            rec.target.append(self.ref.at(tg))
            rec.driven.append(v_prev + f * (sig.speed_mps - v_prev))
            rec.full_pedal.append(sig.pedal >= 0.99)
            self._next += 1
        self._prev = (tr, sig.speed_mps)
        return Status.SUCCEEDED if tr >= self.duration - 1e-9 else Status.RUNNING

    def segments(self) -> list[tuple[str, float, float]]:
        """The parts J2951 is also reported for: each repetition, or each phase of a whole cycle."""
        node = self.node
        if node.repeat > 1:
            one = self.duration / node.repeat
            return [(f"repetition {i + 1}", i * one, (i + 1) * one) for i in range(node.repeat)]
        if node.phase is None and not node.is_file:
            return [(name, a, b) for name, (a, b) in cycles.phases_of(node.cycle).items()]
        return []

    def end(self, run: "Runner", status: Status) -> None:
        self.record.complete = status is Status.SUCCEEDED
        run.step_traces.append(self.record)


def load_trace(node: m.DriveCycle, base: Path):
    trace = cycles.load(base / node.cycle) if node.is_file else cycles.shipped(node.cycle)
    if node.phase is not None:
        start, end = cycles.phases_of(node.cycle)[node.phase]
        trace = trace.phase(start, end, f"{trace.name} {node.phase}")
    return trace.repeated(node.repeat)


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


class ShiftManoeuvre(Action):
    """Seed 000's shift campaign, one shift: reach the speed in the start gear (decelerating with the
    dyno), hold it, apply the pedal, shift, and measure until the clutch is locked again."""

    SETTLE_S = 1.0
    PEDAL_S = 0.5
    AFTER_S = 0.5

    def __init__(self, node: m.ShiftManoeuvre, label: str, index: int):
        self.node, self.label, self.index = node, label, index
        self.timeout_s = node.timeout.value if node.timeout else 120.0

    def start(self, run: "Runner") -> None:
        d = run.driver
        self.rec = ShiftRecord(self.index, self.node.gear_from, self.node.gear_to)
        self.v_start = self.start_speed(d)
        self._stage = "approach"
        self._since = None
        self._prev_decel = d.decelerate_with
        self._prev_mode = (d.gear_mode, d.fixed_gear)
        d.decelerate_with = "dyno"
        d.set_gear_mode("fixed", self.node.gear_from)
        run.drive(ramp_reference(run.sig.speed_mps, self.v_start, 1.5, self.timeout_s))
        self._a_hist = [0.0] * 5
        self._a_prev = None
        self._next_jerk_t = run.sig.t_s

    def start_speed(self, driver) -> float:
        """The speed the manoeuvre starts from: as written, or the one at which gear A turns the
        engine at the written engine speed (DRV-4, the data sheet's ratios and wheel radius)."""
        at = self.node.speed
        if at.dimension != "rotational_speed":
            return at.value
        return road_speed_at(at.value, driver.pt, self.node.gear_from, driver.r)

    def _jerk(self, run: "Runner") -> float | None:
        """da/dt on a fixed 100 Hz grid, after a 50 ms moving average, so it does not depend on the
        control step. None between grid points."""
        t = run.sig.t_s
        if t + 1e-9 < self._next_jerk_t:
            return None
        self._next_jerk_t = t + JERK_STEP_S
        h = self._a_hist
        h.pop(0)
        h.append(run.sig.accel_mps2)
        a = sum(h) / len(h)
        j = None if self._a_prev is None else (a - self._a_prev) / JERK_STEP_S
        self._a_prev = a
        return j

    def update(self, run: "Runner") -> Status:
        sig, d, rec = run.sig, run.driver, self.rec
        jerk = self._jerk(run)
        if self._stage == "approach":
            ok = (abs(sig.speed_mps - self.v_start) < 0.3 / 3.6 and sig.gear == self.node.gear_from
                  and not d.shifting and d.phase == "drive")
            if not ok:
                self._since = None
            elif self._since is None:
                self._since = sig.t_s
            elif sig.t_s - self._since >= self.SETTLE_S:
                self._stage, self._t = "pedal", sig.t_s
                rec.speed_start_kmh = sig.speed_mps * 3.6
                rec.engine_rpm_start = sig.engine_rpm
                d.open_loop_pedal = self.node.pedal.value
            return Status.RUNNING
        if self._stage == "pedal":
            if sig.t_s - self._t >= self.PEDAL_S:
                rec.t_request_s = sig.t_s
                rec.speed_before_kmh = sig.speed_mps * 3.6
                rec.engine_rpm_before = sig.engine_rpm
                if d.kind == "automatic":
                    d.tip(1 if self.node.gear_to > self.node.gear_from else -1)
                else:
                    d.set_gear_mode("fixed", self.node.gear_to)
                self._stage = "shifting"
            return Status.RUNNING
        if jerk is not None and abs(jerk) > rec.peak_jerk_mps3:
            rec.peak_jerk_mps3 = abs(jerk)
        if self._stage == "shifting":
            if sig.gear == self.node.gear_to and not d.shifting and run.vehicle_locked():
                rec.shift_time_s = sig.t_s - rec.t_request_s
                rec.speed_after_kmh = sig.speed_mps * 3.6
                rec.engine_rpm_after = sig.engine_rpm
                self._stage, self._t = "after", sig.t_s
            return Status.RUNNING
        if sig.t_s - self._t >= self.AFTER_S:
            rec.complete = True
            return Status.SUCCEEDED
        return Status.RUNNING

    def end(self, run: "Runner", status: Status) -> None:
        d = run.driver
        d.open_loop_pedal = None
        d.decelerate_with = self._prev_decel
        # the campaign leaves the robot's gear choice as it found it
        mode, gear = self._prev_mode
        d.set_gear_mode(mode, gear)
        run.step_shifts.append(self.rec)

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s in the shift manoeuvre (stage: {self._stage})"


# statements whose action is made from the node and its text alone
_SIMPLE = {m.Accelerate: Accelerate, m.Hold: Hold, m.Wait: Wait, m.Coast: Coast, m.DecelerateWith: DecelerateWith,
           m.SetEnv: SetEnv, m.WhenSet: WhenSet}


def build(node, source: str, counter: list[int], base: Path | None = None) -> Action:
    """The action for a statement; `counter` numbers the step's coastdowns and shift manoeuvres."""
    from maneuver.scheduler import procedure_actions

    label = _text(source, node)
    simple = _SIMPLE.get(type(node)) or procedure_actions.SIMPLE.get(type(node))
    if simple is not None:
        return simple(node, label)
    if isinstance(node, m.ShiftNeutral):
        return Shift(0, label)
    if isinstance(node, m.ShiftAuto):
        return Shift(None, label)  # the robot's or the TCU's own gear choice
    if isinstance(node, m.ShiftGear):
        return Shift(node.gear, label)
    if isinstance(node, m.DriveCycle):
        return DriveCycle(node, label, base or Path("."))
    if isinstance(node, m.ShiftManoeuvre):
        counter[1] += 1
        return ShiftManoeuvre(node, label, counter[1])
    if isinstance(node, m.Coastdown):
        counter[0] += 1
        return Coastdown(node, label, counter[0])
    raise TypeError(f"no action for {type(node).__name__}")
