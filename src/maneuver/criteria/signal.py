"""Checks on signals over a window of a step (`check max speed < 135 km/h during step`): judged at the
step's end from the window statistics the run gathered (record/windows.py)."""

from __future__ import annotations

from maneuver.criteria.base import Judgement
from maneuver.criteria.compare import check_text, decide, display, not_evaluated
from maneuver.model import sequence as m
from maneuver.model.signals import SIGNALS
from maneuver.record.results import CriterionResult
from maneuver.record.windows import WindowStats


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


def judge(step: m.Step, measured, ctx):
    """Every signal check of the step, from its window (in the order the step writes them); a window
    the step's early end cut short is not evaluated."""
    out = []
    for c, w in measured.windows:
        if _cut(c, measured):
            unit_name, _ = display("count" if c.signal.op == "/" else SIGNALS[c.signal.name].dimension)
            out.append(not_evaluated(check_text(c), "signal", unit_name, step.name, measured.cut_short))
        else:
            out.append(judge_signal_check(c, w, step.name))
    return Judgement(out)


def _cut(c: m.SignalCheck, measured) -> bool:
    """Did the step end before the check's window? (a `during first T` window may be whole)"""
    if measured.cut_short is None:
        return False
    return c.window.kind != "first" or measured.elapsed_s < c.window.duration.value - 1e-9
