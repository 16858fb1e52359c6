"""Checks on a step's shift manoeuvres (a gear-shift campaign): per shift (the worst is judged) or
over all of them (max, min, mean), and the campaign's statistics."""

from __future__ import annotations

import math

import numpy as np

from maneuver.criteria.base import Judgement
from maneuver.criteria.compare import check_text, decide, display, judge_value, not_evaluated
from maneuver.model import sequence as m
from maneuver.model.signals import METRICS
from maneuver.record.measurements import ShiftRecord
from maneuver.record.results import CriterionResult


_SHIFT_FIELDS = {"shift_time": "shift_time_s", "peak_jerk": "peak_jerk_mps3"}
_STAT_FIELDS = ("shift_time_s", "speed_before_kmh", "speed_after_kmh", "engine_rpm_before", "engine_rpm_after",
                "peak_jerk_mps3")


def judge_shifts(step: m.Step, records: list[ShiftRecord]):
    if not records:
        return [], None
    done = [r for r in records if r.complete]
    stats = {}
    for f in _STAT_FIELDS:
        vals = np.array([getattr(r, f) for r in done], dtype=float)
        stats[f] = ({"n": int(vals.size), "mean": _r(vals.mean()), "stdev": _r(vals.std(ddof=1) if vals.size > 1 else 0.0),
                     "min": _r(vals.min()), "p50": _r(np.percentile(vals, 50)), "p95": _r(np.percentile(vals, 95)),
                     "max": _r(vals.max())} if vals.size else {"n": 0})
    summary = {"count": len(records), "complete": len(done), "statistics": stats,
               "list": [r.as_dict() for r in records]}
    criteria = []
    for c in step.checks:
        if not (isinstance(c, m.MetricCheck) and METRICS[c.metric.name].source == "shift"):
            continue
        key = _SHIFT_FIELDS[c.metric.name]
        vals = [(getattr(r, key), r) for r in done]
        if not vals:
            criteria.append(CriterionResult(check_text(c), "metric", "", None, None, "", None, "not evaluated",
                                            "no shift completed", step.name))
            continue
        if c.agg is None:  # every shift must pass: judge the worst
            lo_v, lo_r = min(vals, key=lambda x: x[0])
            hi_v, hi_r = max(vals, key=lambda x: x[0])
            unit_name, show = display(METRICS[c.metric.name].dimension)
            ok, actual, t, expected, exp_value = decide(c, lo_v, hi_v, lo_r.t_request_s, hi_r.t_request_s, show,
                                                        unit_name)
            worst = lo_r if actual == lo_v else hi_r
            criteria.append(CriterionResult(
                check_text(c), "metric", expected, exp_value, show(actual), unit_name, t, "passed" if ok else "failed",
                f"worst of {len(vals)} shifts: shift {worst.index} {c.metric.name} {show(actual):.6g} {unit_name}; "
                f"expected {expected}", step.name))
        else:
            arr = np.array([v for v, _ in vals])
            value = {"max": arr.max(), "min": arr.min(), "mean": arr.mean()}[c.agg]
            criteria.append(judge_value(c, float(value), step_end(records), step.name, f"{len(vals)} shifts"))
    return criteria, summary


def step_end(records: list[ShiftRecord]) -> float:
    return max((r.t_request_s for r in records if r.t_request_s == r.t_request_s), default=math.nan)


def _r(x) -> float | None:
    x = float(x)
    return None if x != x else round(x, 6)


def judge(step: m.Step, measured, ctx) -> Judgement:
    """The step's shift checks and the campaign's statistics; a campaign the step's early end cut
    short (its last shift unfinished) is reported, and its checks are not evaluated."""
    criteria, summary = judge_shifts(step, measured.shifts)
    if measured.cut_short and measured.shifts and not measured.shifts[-1].complete:
        criteria = [not_evaluated(c.name, c.kind, c.unit, step.name, measured.cut_short, "its shift campaign")
                    for c in criteria]
    return Judgement(criteria, {"shifts": summary})
