"""Criteria on the step's driven traces (EPA/WLTP windows, SAE J2951 indices) and on its shifts.

Each drive cycle of a step is judged on its own; shift metrics are judged per shift (no aggregate)
or over all the step's shifts (max, min, mean), and summarised with their statistics.
"""

from __future__ import annotations

import math

import numpy as np

from maneuver.analysis import trace as tr
from maneuver.criteria.signal_check import CriterionResult, check_text, decide, display
from maneuver.model import sequence as m
from maneuver.model.signals import METRICS
from maneuver.params.vehicle import Vehicle
from maneuver.scheduler.actions import ShiftRecord, TraceRecord

_WINDOWS = {"epa": (tr.epa_window, "EPA window: 2 mph, +-1 s, excursions under 2 s allowed"),
            "wltp": (tr.wltp_window, "WLTP window: +-2 km/h, +-1 s")}
_J2951_KEYS = {"er": "er_pct", "dr": "dr_pct", "eer": "eer_pct", "ascr": "ascr_pct", "iwr": "iwr_pct",
               "rmsse": "rmsse_kmh"}
_MAX_LISTED = 50


def analyse_trace(rec: TraceRecord, vehicle: Vehicle) -> dict:
    t, target, driven = np.array(rec.t), np.array(rec.target), np.array(rec.driven)
    full = np.array(rec.full_pedal, dtype=bool)
    j = tr.j2951(target, driven, vehicle.road_load.coefficients().si(), vehicle.mass.test_mass_kg)
    windows = {}
    for kind, (fn, _) in _WINDOWS.items():
        v = fn(t, target, driven, full)
        windows[kind] = {"violations": len(v), "list": [x.as_dict() for x in v[:_MAX_LISTED]],
                         "listed": min(len(v), _MAX_LISTED)}
    segments = []
    for name, a, b in rec.segments:  # EPA computes the indices per phase: report them so too
        keep = (t >= a - 1e-9) & (t <= b + 1e-9)
        if keep.sum() >= 10:
            js = tr.j2951(target[keep], driven[keep], vehicle.road_load.coefficients().si(), vehicle.mass.test_mass_kg)
            segments.append({"name": name, "start_s": a, "end_s": b, "j2951": js.as_dict()})
    return {"statement": rec.label, "cycle": rec.cycle, "start_s": round(rec.start_s, 6), "complete": rec.complete,
            "duration_s": round(float(t[-1]) if len(t) else 0.0, 3), "j2951": j.as_dict(), "windows": windows,
            "segments": segments}


def judge_traces(step: m.Step, records: list[TraceRecord], vehicle: Vehicle):
    if not records:
        return [], []
    tables = [analyse_trace(r, vehicle) for r in records]
    criteria = []
    for rec, table in zip(records, tables):
        tag = f"{rec.label}"
        end = rec.start_s + table["duration_s"]
        for c in step.checks:
            if isinstance(c, m.TraceWindowCheck):
                w = table["windows"][c.kind]
                n = w["violations"]
                first = w["list"][:3]
                where = ", ".join(f"{v['start_s']:.1f}-{v['end_s']:.1f} s {v['side']} by {v['worst_kmh']:.2f} km/h"
                                  for v in first)
                criteria.append(CriterionResult(
                    name=f"check trace within {c.kind} window", kind="trace_window",
                    expected="0 violations", expected_value=0.0, actual=float(n), unit="violations",
                    time_s=(first[0]["start_s"] + rec.start_s) if first else end,
                    verdict="passed" if n == 0 else "failed",
                    message=f"{tag}: {n} violation(s) of the {_WINDOWS[c.kind][1]}" + (f": {where}" if n else ""),
                    step=step.name, details=tuple(w["list"])))
            elif isinstance(c, m.MetricCheck) and METRICS[c.metric.name].source == "trace":
                if c.metric.name == "violations":
                    value = float(table["windows"]["epa"]["violations"])
                else:
                    value = table["j2951"][_J2951_KEYS[c.metric.name]]
                    if value is None:  # a target that never moves has no J2951 rating
                        criteria.append(CriterionResult(check_text(c), "metric", "", None, None, "", end,
                                                        "not evaluated", f"{tag}: the trace never moves",
                                                        step.name))
                        continue
                    value = value / 3.6 if c.metric.name == "rmsse" else value / 100.0  # back to SI
                criteria.append(_judge_value(c, value, end, step.name, tag))
    return criteria, tables


def _judge_value(c: m.MetricCheck, value: float, t: float, step: str, tag: str) -> CriterionResult:
    unit_name, show = display(METRICS[c.metric.name].dimension)
    ok, actual, _, expected, exp_value = decide(c, value, value, t, t, show, unit_name)
    return CriterionResult(check_text(c), "metric", expected, exp_value, show(actual), unit_name, t,
                           "passed" if ok else "failed",
                           f"{tag}: {c.metric.name} {show(actual):.6g} {unit_name}; expected {expected}".replace("  ", " "),
                           step)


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
            criteria.append(_judge_value(c, float(value), step_end(records), step.name, f"{len(vals)} shifts"))
    return criteria, summary


def step_end(records: list[ShiftRecord]) -> float:
    return max((r.t_request_s for r in records if r.t_request_s == r.t_request_s), default=math.nan)


def _r(x) -> float | None:
    x = float(x)
    return None if x != x else round(x, 6)
