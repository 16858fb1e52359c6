"""The key figures of a run, flattened from its result.json: what a baseline compares and a study
summarises. Names are paths, `step/coastdown2/band125-115/t_s`, stable from run to run.
"""

from __future__ import annotations

_FIT = ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2")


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
