"""What every comparison check shares: its text as written, its display unit, and its decision from
the smallest and largest value it judges."""

from __future__ import annotations

from maneuver import units
from maneuver.model import sequence as m
from maneuver.model.signals import METRICS
from maneuver.record.results import CriterionResult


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


def judge_value(c: m.MetricCheck, value: float, t: float, step: str, tag: str, which: str = "") -> CriterionResult:
    """A check on one figure (a J2951 rating, a shift statistic), as `tag` names where it comes from;
    `which` qualifies its name when the step judges it more than once (" (cycle 2)")."""
    unit_name, show = display(METRICS[c.metric.name].dimension)
    ok, actual, _, expected, exp_value = decide(c, value, value, t, t, show, unit_name)
    return CriterionResult(check_text(c) + which, "metric", expected, exp_value, show(actual), unit_name, t,
                           "passed" if ok else "failed",
                           f"{tag}: {c.metric.name} {show(actual):.6g} {unit_name}; expected {expected}".replace("  ", " "),
                           step)


def not_evaluated(name: str, kind: str, unit: str, step: str, cut_short: str, what: str = "its window") -> CriterionResult:
    """A check the step's early end left without the data it judges: neither passed nor failed."""
    return CriterionResult(name, kind, "", None, None, unit, None, "not evaluated",
                           f"not evaluated: the step ended before {what} did ({cut_short})", step)
