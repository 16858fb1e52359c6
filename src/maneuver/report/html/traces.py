"""A drive-cycle step in report.html: the violations of each speed window the step checks, every
SAE J2951 rating (whole trace and per repetition or phase), and the driven speed against the
target inside the checked windows as the regulations draw them, with the speed error below."""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from maneuver.report.html.charts import GREY, LIMIT, MEASURED, TARGET, WINDOW, Chart, Charts
from maneuver.report.html.data import RunFolder, decimate, rounded
from maneuver.report.html.markup import _e, _num, _table, _verdict

MPH_KMH = 1.609344
#: how each window is drawn: half its speed tolerance in km/h, its time tolerance in s, its text, colours
WINDOWS = {
    "epa": (2.0 * MPH_KMH, 1.0, "EPA window: 2 mph above the highest and below the lowest target within +-1 s "
            "(40 CFR 86.115-78); excursions under 2 s allowed", WINDOW),
    "wltp": (2.0, 1.0, "WLTP window: 2 km/h above the highest and below the lowest target within +-1 s "
             "(GTR 15 Annex 6)", "#238b45"),
}
J2951 = (("er_pct", "ER %"), ("dr_pct", "DR %"), ("eer_pct", "EER %"), ("ascr_pct", "ASCR %"), ("iwr_pct", "IWR %"),
         ("rmsse_kmh", "RMSSE km/h"))


def checked_windows(step: dict) -> list[str]:
    """The windows the step's checks judge (`check violations` counts the EPA window's)."""
    out = []
    for c in step["criteria"]:
        name = c["name"].lower()
        kind = None
        if c["kind"] == "trace_window":
            kind = "wltp" if "wltp" in name else "epa"
        elif c["kind"] == "metric" and name.split()[1:2] == ["violations"]:
            kind = "epa"
        if kind and kind not in out:
            out.append(kind)
    return out


def _rating_checks(step: dict) -> dict[str, list[dict]]:
    """J2951 key -> the step's metric checks of it."""
    names = {key.split("_")[0]: key for key, _ in J2951}
    out: dict[str, list[dict]] = {}
    for c in step["criteria"]:
        words = c["name"].split()
        if c["kind"] == "metric" and len(words) > 1 and words[1] in names:
            out.setdefault(names[words[1]], []).append(c)
    return out


def ratings_table(step: dict, tr: dict) -> str:
    rows = [["whole trace", _e(tr["cycle"]), *[_num(tr["j2951"].get(k), ".3f") for k, _ in J2951]]]
    for seg in tr["segments"]:
        rows.append([_e(seg["name"]), f"{seg['start_s']:g}-{seg['end_s']:g} s",
                     *[_num(seg["j2951"].get(k), ".3f") for k, _ in J2951]])
    checks = _rating_checks(step)
    if checks:
        cells = []
        for k, _ in J2951:
            mine = [c for c in checks.get(k, []) if tr["statement"] in c["message"] or len(step["traces"]) == 1]
            cells.append("<br>".join(f"{_e(c['expected'])} {_verdict(c['verdict'])}" for c in mine) or
                         "<span class='not'>not checked</span>")
        rows.append(["<b>checked</b>", "", *cells])
    return _table(["SAE J2951", "part", *[h for _, h in J2951]], rows, cls="key")


def violations_table(step: dict, tr: dict) -> str:
    kinds = checked_windows(step)
    if not kinds:
        return "<p class='not'>No speed window is checked in this step.</p>"
    rows = []
    for kind in kinds:
        w = tr["windows"][kind]
        listed = "; ".join(f"{v['start_s']:.1f}-{v['end_s']:.1f} s {v['side']} by {v['worst_kmh']:.2f} km/h"
                           for v in w["list"]) or "none"
        more = f" (first {w['listed']} listed)" if w["listed"] < w["violations"] else ""
        rows.append([f"<b>{kind.upper()}</b><br><small>{_e(WINDOWS[kind][2])}</small>",
                     _verdict("passed" if not w["violations"] else "failed"),
                     str(w["violations"]), listed + more])
    return _table(["window checked", "verdict", "violations", "where (trace time)"], rows, cls="key")


def envelope(target: np.ndarray, half_width_s: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Highest and lowest target within +-half_width_s of each sample (physics.md TR-1)."""
    k = max(int(round(half_width_s / dt)), 0)
    win = sliding_window_view(np.pad(target, k, mode="edge"), 2 * k + 1)
    return win.max(axis=1), win.min(axis=1)


def trace_charts(run: RunFolder, step: dict, tr: dict) -> tuple[Chart, Chart]:
    t0 = tr["start_s"]
    t, v, target = run.window(t0, t0 + tr["duration_s"], "speed_kmh", "target_speed_kmh")
    x = t - t0
    dec = decimate(x, v)
    xs = rounded(dec.take(x), 2)
    speed = Chart(f"{tr['cycle']}: driven speed against the target", "trace time, s", "km/h", xs, height=300,
                  note="drag to zoom, double-click to zoom out")
    err = Chart(f"{tr['cycle']}: speed error, driven − target", "trace time, s", "km/h", xs, height=180)
    kinds = checked_windows(step)
    for kind in kinds:
        tol, half, text, color = WINDOWS[kind]
        hi, lo = envelope(target, half, run.record_dt_s)
        name = kind.upper()
        a = speed.add(f"{name} window, upper", rounded(dec.upper(hi + tol), 3), color, width=0.8)
        b = speed.add(f"{name} window, lower", rounded(dec.lower(lo - tol), 3), color, width=0.8)
        speed.band(a, b, _fill(color))
        a = err.add(f"{name} window, upper", rounded(dec.upper(hi + tol - target), 3), color, width=0.8)
        b = err.add(f"{name} window, lower", rounded(dec.lower(lo - tol - target), 3), color, width=0.8)
        err.band(a, b, _fill(color))
        speed.key(color, _e(text))
        for viol in tr["windows"][kind]["list"]:
            for ch in (speed, err):
                ch.mark("xspan", LIMIT, x0=viol["start_s"], x1=viol["end_s"], alpha=0.3,
                        label=f"{name} {viol['side']} {viol['worst_kmh']:.1f} km/h" if ch is speed else None)
        if tr["windows"][kind]["list"]:
            speed.key(LIMIT, f"{name} window violations (as judged: {_e(tr['windows'][kind]['violations'])})")
    if not kinds:
        speed.key(GREY, "no speed window is checked in this step, so none is drawn")
    speed.add("target", rounded(dec.take(target), 3), TARGET, width=1.2)
    speed.add("driven", rounded(dec.take(v), 3), MEASURED, width=1.2)
    err.add("driven − target", rounded(dec.take(v - target), 3), MEASURED, width=1)
    err.mark("hline", GREY, y=0)
    for seg in tr["segments"]:
        for ch in (speed, err):
            ch.mark("vline", GREY, x=seg["start_s"], label=seg["name"] if ch is speed else None)
    return speed, err


def _fill(color: str) -> str:
    r, g, b = (int(color[i:i + 2], 16) for i in (1, 3, 5))
    return f"rgba({r},{g},{b},0.15)"


def trace_figures(run: RunFolder, step: dict, charts: Charts) -> str:
    out = []
    for tr in step["traces"]:
        state = "" if tr["complete"] else " <b>(cut short)</b>"
        out.append(f"<h4>Drive cycle {_e(tr['cycle'])} <small class='not'>({_e(tr['statement'])}, run time "
                   f"{tr['start_s']:.2f}-{tr['start_s'] + tr['duration_s']:.2f} s)</small>{state}</h4>")
        out.append(violations_table(step, tr))
        out.append(ratings_table(step, tr))
        out.append(charts.group(*trace_charts(run, step, tr)))
    return "".join(out)


def window_lists(step: dict) -> str:
    """Every listed violation of both windows, checked or not (details)."""
    kinds = checked_windows(step)
    out = []
    for tr in step["traces"]:
        for kind, w in tr["windows"].items():
            state = "checked" if kind in kinds else "not checked in this step"
            rows = [[f"{v['start_s']:.1f}", f"{v['end_s']:.1f}", f"{v['start_s'] + tr['start_s']:.2f}",
                     f"{v['duration_s']:.1f}", _e(v["side"]), f"{v['worst_kmh']:.2f}"] for v in w["list"]]
            out.append(f"<p>{_e(tr['cycle'])}, {kind.upper()} window ({state}): {w['violations']} violation(s)</p>"
                       + (_table(["start s", "end s", "run time s", "duration s", "side", "worst km/h"], rows)
                          if rows else ""))
    return "".join(out)
