"""Criteria on the step's driven traces (EPA/WLTP windows, SAE J2951 indices) and on its shifts.

Each drive cycle of a step is judged on its own; shift metrics are judged per shift (no aggregate)
or over all the step's shifts (max, min, mean), and summarised with their statistics.
"""

from __future__ import annotations

import numpy as np

from maneuver.analysis import trace as tr
from maneuver.criteria.base import Judgement
from maneuver.criteria.compare import check_text, judge_value, not_evaluated
from maneuver.model import sequence as m
from maneuver.model.signals import METRICS
from maneuver.params.vehicle import Vehicle
from maneuver.record.measurements import TraceRecord
from maneuver.record.results import CriterionResult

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


def qualifier(index: int, n_cycles: int) -> str:
    """What tells a check on one of a step's several drive cycles from the same check on another."""
    return f" (cycle {index + 1})" if n_cycles > 1 else ""


def judge_traces(step: m.Step, records: list[TraceRecord], vehicle: Vehicle, n_cycles: int | None = None):
    """-> (criteria, trace tables); `n_cycles` is how many cycles the step drove (its checks are named
    by cycle when there are several, so that every check of the step has a name of its own)."""
    if not records:
        return [], []
    n_cycles = len(records) if n_cycles is None else n_cycles
    tables = [analyse_trace(r, vehicle) for r in records]
    criteria = []
    for i, (rec, table) in enumerate(zip(records, tables)):
        tag = f"{rec.label}"
        which = qualifier(i, n_cycles)
        end = rec.start_s + table["duration_s"]
        for c in step.checks:
            if isinstance(c, m.TraceWindowCheck):
                w = table["windows"][c.kind]
                n = w["violations"]
                first = w["list"][:3]
                where = ", ".join(f"{v['start_s']:.1f}-{v['end_s']:.1f} s {v['side']} by {v['worst_kmh']:.2f} km/h"
                                  for v in first)
                criteria.append(CriterionResult(
                    name=f"check trace within {c.kind} window{which}", kind="trace_window",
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
                        criteria.append(CriterionResult(check_text(c) + which, "metric", "", None, None, "", end,
                                                        "not evaluated", f"{tag}: the trace never moves",
                                                        step.name))
                        continue
                    value = value / 3.6 if c.metric.name == "rmsse" else value / 100.0  # back to SI
                criteria.append(judge_value(c, value, end, step.name, tag, which))
    return criteria, tables


def judge(step: m.Step, measured, ctx) -> Judgement:
    """Each drive cycle of the step: its speed windows and its SAE J2951 ratings; a cycle the step's
    early end cut short is reported, and its checks are not evaluated."""
    records = measured.traces
    criteria, tables = judge_traces(step, records, ctx.vehicle)
    if measured.cut_short and records and not records[-1].complete:
        criteria, _ = judge_traces(step, records[:-1], ctx.vehicle, len(records))
        which = qualifier(len(records) - 1, len(records))
        for c in step.checks:
            if isinstance(c, m.TraceWindowCheck):
                criteria.append(not_evaluated(f"check trace within {c.kind} window{which}", "trace_window", "violations",
                                              step.name, measured.cut_short, records[-1].label))
            elif isinstance(c, m.MetricCheck) and METRICS[c.metric.name].source == "trace":
                criteria.append(not_evaluated(check_text(c) + which, "metric", "", step.name, measured.cut_short,
                                              records[-1].label))
    return Judgement(criteria, {"traces": tables})
