"""The key figures of a run, flattened from its result.json: what a baseline compares and a study
summarises. Names are paths, `step/coastdown2/band125-115/t_s`, stable from run to run.
"""

from __future__ import annotations

import re

_FIT = ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2")
#: figures that describe a run rather than measure it: kept (a trend may show them), never a drift
METADATA = ("duration_s",)


def key_figures(result: dict) -> dict[str, float | str]:
    out: dict[str, float | str] = {"verdict": result["verdict"], "duration_s": result["duration_s"]}
    for key, value in ((result.get("settings") or {}).get("variation") or {}).items():
        out[f"parameter/{key}"] = value
    for step in result["steps"]:
        name = step["name"]
        out[f"{name}/verdict"] = step["verdict"]
        for i, c in enumerate(step["criteria"], 1):
            out[f"{name}/check{i}/verdict"] = c["verdict"]
            if isinstance(c.get("actual"), (int, float)):
                out[f"{name}/check{i}/actual"] = c["actual"]
        _coastdowns(out, name, step)
        _traces_and_shifts(out, name, step)
    return out


def _coastdowns(out: dict, name: str, step: dict) -> None:
    for cd in step.get("coastdowns") or []:
        if cd.get("superseded"):
            continue  # measured on a dyno setting that then changed: not judged, not compared
        base = f"{name}/coastdown{cd['index']}"
        for b in cd["bands"]:
            if b["t_measured_s"] is not None:
                out[f"{base}/band{b['v_high_kmh']:g}-{b['v_low_kmh']:g}/t_s"] = b["t_measured_s"]
        for k in _FIT:
            if (cd.get("fit") or {}).get(k) is not None:
                out[f"{base}/fit/{k}"] = cd["fit"][k]
    stats = (step.get("statistics") or {}).get("fit") or {}
    for k in _FIT:
        if k in stats:
            out[f"{name}/statistics/{k}/mean"] = stats[k]["mean"]
            out[f"{name}/statistics/{k}/stdev"] = stats[k]["stdev"]


def _traces_and_shifts(out: dict, name: str, step: dict) -> None:
    for i, tr in enumerate(step.get("traces") or [], 1):
        for k, v in (tr.get("j2951") or {}).items():
            out[f"{name}/trace{i}/{k}"] = v
        for w, win in (tr.get("windows") or {}).items():
            out[f"{name}/trace{i}/{w}_violations"] = win["violations"]
    shifts = step.get("shifts") or {}
    if shifts:
        out[f"{name}/shifts/count"] = shifts["count"]
        for k, v in shifts["statistics"].items():
            out[f"{name}/shifts/{k}/mean"] = v["mean"]


def numeric(figures: dict) -> dict[str, float]:
    return {k: float(v) for k, v in figures.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


# ---- figures named as a person reads them ------------------------------------------------------

_QUANTITY = {"f0_N": "f0, N", "f1_N_per_kmh": "f1, N/(km/h)", "f2_N_per_kmh2": "f2, N/(km/h)^2", "t_s": "time, s",
             "er_pct": "ER, %", "dr_pct": "DR, %", "eer_pct": "EER, %", "ascr_pct": "ASCR, %", "iwr_pct": "IWR, %",
             "rmsse_kmh": "RMSSE, km/h", "epa_violations": "EPA window violations",
             "wltp_violations": "WLTP window violations", "count": "count", "verdict": "verdict",
             "duration_s": "duration (simulated), s"}
_PATTERNS = [
    (r"coastdown(\d+)/band([\d.]+)-([\d.]+)/t_s", lambda m: f"coastdown {m[1]}, band {m[2]}-{m[3]} km/h, time s"),
    (r"coastdown(\d+)/fit/(\w+)", lambda m: f"coastdown {m[1]}, fitted {_QUANTITY.get(m[2], m[2])}"),
    (r"statistics/(\w+)/(mean|stdev)", lambda m: f"{'mean' if m[2] == 'mean' else 'sd'} over the coastdowns, "
                                               f"fitted {_QUANTITY.get(m[1], m[1])}"),
    (r"trace(\d+)/(\w+)", lambda m: f"drive cycle {m[1]}, {_QUANTITY.get(m[2], m[2].replace('_', ' '))}"),
    (r"shifts/count", lambda m: "shifts, count"),
    (r"shifts/(\w+)/mean", lambda m: f"shifts, mean {m[1].replace('_', ' ')}"),
]


def describe(figure: str, checks: dict[str, str] | None = None) -> str:
    """A key figure's path as a person reads it: `coastdowns/coastdown2/band75-65/t_s` is
    'coastdowns: coastdown 2, band 75-65 km/h, time s'; `coastdowns/check3/actual` is the check's own
    name, when `checks` (path prefix -> criterion name and unit, from the run's result.json) has it."""
    if figure.startswith("parameter/"):
        return "parameter " + figure.removeprefix("parameter/")
    if "/" not in figure:
        return _QUANTITY.get(figure, figure)
    step, rest = figure.split("/", 1)
    m = re.fullmatch(r"check(\d+)/(actual|verdict)", rest)
    if m:
        name = (checks or {}).get(f"{step}/check{m[1]}", f"check {m[1]}")
        return f"{step}: {name}" + (" (verdict)" if m[2] == "verdict" else "")
    for pattern, label in _PATTERNS:
        m = re.fullmatch(pattern, rest)
        if m:
            return f"{step}: {label(m)}"
    return f"{step}: {rest.replace('/', ', ')}"


def check_names(result: dict) -> dict[str, str]:
    """`step/checkN` -> the criterion's name and unit, as key_figures numbers them."""
    out = {}
    for step in result.get("steps") or []:
        for i, c in enumerate(step.get("criteria") or [], 1):
            unit = f", {c['unit']}" if c.get("unit") else ""
            out[f"{step['name']}/check{i}"] = f"{c['name'].removeprefix('check ')}{unit}"
    return out
