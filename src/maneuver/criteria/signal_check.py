"""Checks on signals over a window of a step, evaluated as the run goes in bounded memory.

Every form of check is decided by the minimum, the maximum or the mean of the signal over its
window ("every sample < L" is "max < L"), so a window keeps only those and when they happened;
"during last T" keeps a ring of the last T seconds.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from maneuver import units
from maneuver.model import sequence as m
from maneuver.model.signals import SIGNALS


@dataclass(frozen=True, slots=True)
class CriterionResult:
    name: str  # the check as the user wrote it
    kind: str  # signal | band_time | coefficient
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


class WindowStats:
    __slots__ = ("kind", "duration", "n", "total", "vmin", "vmax", "tmin", "tmax", "last", "tlast", "ring")

    def __init__(self, window: m.Window, dt: float):
        self.kind = window.kind
        self.duration = window.duration.value if window.duration is not None else math.inf
        self.n = 0
        self.total = 0.0
        self.vmin = math.inf
        self.vmax = -math.inf
        self.tmin = self.tmax = self.last = self.tlast = math.nan
        size = int(self.duration / dt) + 2 if self.kind == "last" else 0
        self.ring: deque | None = deque(maxlen=size) if self.kind == "last" else None

    def observe(self, t_rel: float, t_abs: float, value: float) -> None:
        if self.ring is not None:
            self.ring.append((t_abs, value))
            return
        self.last, self.tlast = value, t_abs
        if self.kind == "first" and t_rel > self.duration:
            return
        self._add(value, t_abs)

    def _add(self, value: float, t: float) -> None:
        self.n += 1
        self.total += value
        if value < self.vmin:
            self.vmin, self.tmin = value, t
        if value > self.vmax:
            self.vmax, self.tmax = value, t

    def finish(self) -> None:
        """Fold the ring of a 'last T' window into the statistics."""
        if self.ring is None:
            if self.kind == "end" and self.n:
                self.n, self.total = 1, self.last
                self.vmin = self.vmax = self.last
                self.tmin = self.tmax = self.tlast
            return
        if not self.ring:
            return
        t_end = self.ring[-1][0]
        self.tlast, self.last = t_end, self.ring[-1][1]
        for t, v in self.ring:
            if t >= t_end - self.duration - 1e-9:
                self._add(v, t)
        self.ring = None


def _window_text(w: m.Window) -> str:
    if w.kind == "step":
        return "during step"
    if w.kind == "end":
        return "at end"
    return f"during {w.kind} {w.duration.text}"


def check_text(c: m.SignalCheck | m.MetricCheck) -> str:
    ref = c.signal if isinstance(c, m.SignalCheck) else c.metric
    sig = (c.agg + " " if c.agg else "") + ref.label()
    if c.kind == "compare":
        body = f"{sig} {c.op} {c.value.text}"
    elif c.kind == "between":
        body = f"{sig} between {c.value.text} and {c.high.text}"
    else:
        tol = f"within {c.tol.text}" if c.tol_relative else f"+- {c.tol.text}"
        body = f"{sig} = {c.value.text} {tol}"
    if isinstance(c, m.SignalCheck):
        return f"check {body} {_window_text(c.window)}"
    return f"check {body}"


def display(dimension: str):
    """(unit name, SI -> display function) for a dimension."""
    unit_name = units.DISPLAY.get(dimension, "")
    unit = units.UNITS.get(unit_name)
    return unit_name, ((lambda x: unit.from_si(x)) if unit else (lambda x: x))


def decide(c: m.SignalCheck | m.MetricCheck, lo: float, hi: float, t_lo: float, t_hi: float, show, unit_name: str):
    """Judge a comparison from the smallest and largest value in its window (equal for one value).

    -> (passed, the deciding value SI, its time, expected text, expected value in display units)
    """
    if c.kind == "compare":
        limit = c.value.value
        if c.op in ("<", "<="):
            actual, t = hi, t_hi
            ok = actual < limit if c.op == "<" else actual <= limit
        else:
            actual, t = lo, t_lo
            ok = actual > limit if c.op == ">" else actual >= limit
        return ok, actual, t, f"{c.op} {show(limit):.6g} {unit_name}".strip(), show(limit)
    if c.kind == "between":
        a, b = c.value.value, c.high.value
        actual, t = (lo, t_lo) if a - lo >= hi - b else (hi, t_hi)
        return lo >= a and hi <= b, actual, t, f"between {show(a):.6g} and {show(b):.6g} {unit_name}".strip(), None
    nominal = c.value.value
    tol = c.tol.value * abs(nominal) if c.tol_relative else c.tol.value
    actual, t = (hi, t_hi) if abs(hi - nominal) >= abs(lo - nominal) else (lo, t_lo)
    ok = abs(actual - nominal) <= tol + 1e-12
    expected = f"{show(nominal):.6g} +- {show(nominal + tol) - show(nominal):.4g} {unit_name}".strip()
    return ok, actual, t, expected, show(nominal)


def judge_signal_check(c: m.SignalCheck, w: WindowStats, step: str) -> CriterionResult:
    w.finish()
    unit_name, show = display("count" if c.signal.op == "/" else SIGNALS[c.signal.name].dimension)
    name = check_text(c)
    if w.n == 0:
        return CriterionResult(name, "signal", "", None, None, unit_name, None, "not evaluated",
                               "the window holds no samples", step)
    # which statistic decides, and when it happened
    if c.agg == "mean":
        lo = hi = w.total / w.n
        t_lo = t_hi = w.tlast
    elif c.agg == "max":
        lo = hi = w.vmax
        t_lo = t_hi = w.tmax
    elif c.agg == "min":
        lo = hi = w.vmin
        t_lo = t_hi = w.tmin
    else:
        lo, hi, t_lo, t_hi = w.vmin, w.vmax, w.tmin, w.tmax
    ok, actual, t, expected, exp_value = decide(c, lo, hi, t_lo, t_hi, show, unit_name)
    what = f"{c.agg} {c.signal.label()}" if c.agg else f"worst {c.signal.label()}"
    message = f"{what} {show(actual):.6g} {unit_name} at t = {t:.2f} s; expected {expected}".replace("  ", " ")
    return CriterionResult(name, "signal", expected, exp_value, show(actual), unit_name, t,
                           "passed" if ok else "failed", message, step)
