"""Shift campaigns and bench procedures in report.html: a campaign's statistics; a calibration's
coefficients, points and curve; the passes of a road-load setting or precision loop; the dyno
setting a step leaves; a variant's predicted road load."""

from __future__ import annotations

import numpy as np

from maneuver.report.html.charts import MEASURED, TARGET, Chart, Charts
from maneuver.report.html.data import rounded
from maneuver.report.html.markup import _e, _num, _table, _verdict, details

_SHIFT_FIELDS = (("shift_time_s", "shift time", "s", ".3f"), ("peak_jerk_mps3", "peak jerk", "m/s^3", ".2f"),
                 ("speed_before_kmh", "speed at the request", "km/h", ".2f"),
                 ("speed_after_kmh", "speed at the end", "km/h", ".2f"),
                 ("engine_rpm_before", "engine speed at the request", "rpm", ".0f"),
                 ("engine_rpm_after", "engine speed at the end", "rpm", ".0f"))
_STATS = ("n", "mean", "stdev", "min", "p50", "p95", "max")


def _coefs(d: dict) -> str:
    return f"{d['f0_N']:.2f} N / {d['f1_N_per_kmh']:.4f} N/(km/h) / {d['f2_N_per_kmh2']:.5f} N/(km/h)^2"


def shift_figures(step: dict, charts: Charts) -> str:
    sh = step.get("shifts")
    if not sh:
        return ""
    st = sh["statistics"]
    rows = []
    for key, name, unit, fmt in _SHIFT_FIELDS:
        s = st.get(key) or {}
        rows.append([f"{name}, {unit}"] + [_e(s.get("n", 0))]
                    + [_num(s.get(k), fmt if k != "stdev" else ".2g") for k in _STATS[1:]])
    out = [f"<h4>Shift campaign: {sh['count']} shifts, {sh['complete']} complete</h4>",
           _table(["over the complete shifts", "n", "mean", "sd", "min", "median", "p95", "max"], rows, cls="key")]
    done = [s for s in sh["list"] if s["complete"]]
    if done:
        ch = Chart("Each shift: shift time and peak jerk", "shift", "shift time, s",
                   [s["index"] for s in sh["list"]], height=220, y2_label="peak jerk, m/s^3")
        ch.add("shift time, s", [s["shift_time_s"] for s in sh["list"]], TARGET, kind="points", size=5)
        ch.add("peak jerk, m/s^3", [s["peak_jerk_mps3"] for s in sh["list"]], MEASURED, kind="points", size=5,
               scale="y2")
        out.append(charts.place(ch))
    return "".join(out)


def shift_list(step: dict) -> str:
    sh = step.get("shifts")
    if not sh:
        return ""
    rows = [[_e(s["index"]), f"{s['gear_from']} &rarr; {s['gear_to']}", _num(s["t_request_s"], ".2f"),
             _num(s["shift_time_s"], ".3f"), _num(s["speed_before_kmh"], ".2f"), _num(s["speed_after_kmh"], ".2f"),
             _num(s["engine_rpm_before"], ".0f"), _num(s["engine_rpm_after"], ".0f"), _num(s["peak_jerk_mps3"], ".2f"),
             _verdict("passed" if s["complete"] else "failed")] for s in sh["list"]]
    return details(f"Every shift ({len(rows)})", _table(
        ["shift", "gears", "request s", "shift time s", "speed before km/h", "speed after km/h", "rpm before",
         "rpm after", "peak jerk m/s^3", "complete"], rows))


def _calibration(cal: dict, charts: Charts) -> str:
    out = [f"<h4>Parasitic-loss calibration, {_e(cal['mode'])}</h4><p>{_e(cal['description'])}</p>",
           _table(["F_p(v)", "f0 N", "f1 N/(km/h)", "f2 N/(km/h)^2", "rms residual N"],
                  [["calibrated", f"{cal['f0_N']:.3f}", f"{cal['f1_N_per_kmh']:.5f}", f"{cal['f2_N_per_kmh2']:.6f}",
                    _num(cal.get("rms_residual_N"), ".4f")]], cls="key")]
    pts = sorted(cal["points"], key=lambda p: p["speed_kmh"])
    if pts:
        x = np.array([p["speed_kmh"] for p in pts])
        ch = Chart(f"Parasitic loss, {cal['mode']}: measured points and the calibrated curve", "km/h", "N",
                   rounded(x, 3), height=220)
        ch.add("calibrated F_p(v)", rounded(cal["f0_N"] + cal["f1_N_per_kmh"] * x + cal["f2_N_per_kmh2"] * x * x, 4),
               TARGET)
        ch.add("measured", [round(p["loss_N"], 4) for p in pts], MEASURED, kind="points", size=7)
        out.append(charts.place(ch))
    return "".join(out)


def _iterations(its: list[dict]) -> str:
    rows = [[_e(i["pass"]), _e(i["coastdown"]), _coefs(i["dyno_set"]), _coefs(i["fit"]) if i.get("fit") else "-",
             _num(i["band_error_pct"], ".3f"), _e(i.get("bands_outside", "")), _num(i["force_error_N"], ".2f"),
             _num(i["precision_pct"], ".4f"), _verdict("passed" if i["met"] else "failed")] for i in its]
    cond = its[0]["condition"] if its else ""
    return (f"<h4>Passes of the repeat until: {_e(cond)}</h4>" + _table(
        ["pass", "coastdown", "dyno set f0 / f1 / f2", "fitted f0 / f1 / f2", "worst band error %", "bands outside",
         "force error N", "precision %", "met"], rows, cls="key"))


def _prediction(p: dict, step: dict) -> str:
    checks = [c for c in step["criteria"] if c["kind"] == "prediction"]
    lines = [f"reference step {_e(p['reference_step'])}, variant step {_e(p['variant_step'])}",
             f"contribution of the variant: f0 {p['contribution']['f0_N']:+.2f} N, f2 "
             f"{p['contribution']['f2_N_per_kmh2']:+.6f} N/(km/h)^2",
             f"predicted: f0 {p['predicted']['f0_N']:.2f} N, f2 {p['predicted']['f2_N_per_kmh2']:.5f} N/(km/h)^2"]
    if p.get("truth"):
        lines.append(f"measured on the variant: f0 {p['truth']['f0_N']:.2f} N, "
                     f"f2 {p['truth']['f2_N_per_kmh2']:.5f} N/(km/h)^2")
    lines += [f"{_e(c['name'])}: {_verdict(c['verdict'])} ({_e(c['message'])})" for c in checks]
    return (f"<h4>Predicted road load of {_e(p['variant'])}</h4>" + "".join(f"<p>{x}</p>" for x in lines)
            + _table(["speed km/h", "predicted N", "measured N", "difference %"],
                     [[f"{x['speed_kmh']:g}", f"{x['predicted_N']:.1f}", _num(x.get("truth_N"), ".1f"),
                       _num(x.get("difference_pct"), "+.2f")] for x in p["speeds"]], cls="key"))


def procedure_figures(step: dict, charts: Charts) -> str:
    proc = step.get("procedures") or {}
    out = []
    if "car" in proc:
        out.append(f"<p>Car on the rollers: <b>{_e(proc['car'])}</b></p>")
    if "calibration" in proc:
        out.append(_calibration(proc["calibration"], charts))
    if "iterations" in proc:
        out.append(_iterations(proc["iterations"]))
    if "dyno_set" in proc:
        out.append(f"<p>Dyno setting at the end of the step: {_coefs(proc['dyno_set'])}</p>")
    if "prediction" in proc:
        out.append(_prediction(proc["prediction"], step))
    return "".join(out)


def calibration_points(step: dict) -> str:
    cal = (step.get("procedures") or {}).get("calibration")
    if not cal:
        return ""
    return details(f"Calibration points ({len(cal['points'])})", _table(
        ["speed km/h", "loss N"], [[f"{p['speed_kmh']:g}", f"{p['loss_N']:.3f}"] for p in cal["points"]]))
