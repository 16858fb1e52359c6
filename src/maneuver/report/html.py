"""report.html: one self-contained file (plots embedded as PNG data) made from a run folder's
result.json, recording and event log (docs/reports.md).

What each step shows depends on what it did:
- a drive cycle: the driven speed against the target, the WLTP window around it, and every
  listed violation marked;
- a coastdown: the band table, and the measured against the target band forces with the fit;
- a per-wheel bench: the wheel and roller speeds;
- the procedures: the calibration's points and curve, the passes of a repeat until, the prediction.
"""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import numpy as np

from maneuver.report.recording import read_recording

_CSS = """body{font-family:system-ui,sans-serif;margin:2em;max-width:1150px;color:#222}
table{border-collapse:collapse;margin:.6em 0 1.2em}td,th{border:1px solid #ccc;padding:.25em .6em;font-size:.9em}
th{background:#f3f3f3}.passed{color:#17702a;font-weight:600}.failed,.aborted,.missing{color:#b00020;font-weight:600}
.skipped,.not{color:#777}img{max-width:100%;border:1px solid #ddd;margin:.4em 0}h2{border-bottom:1px solid #ddd}"""


def _e(x) -> str:
    return html.escape("" if x is None else str(x))


def _num(x, fmt: str = ".4g") -> str:
    return "-" if x is None else format(x, fmt)


def _verdict(v: str) -> str:
    return f'<span class="{_e(v.split()[0])}">{_e(v)}</span>'


def _table(head: list[str], rows: list[list[str]]) -> str:
    out = ["<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows]
    return "".join(out) + "</table>"


class _Recording:
    def __init__(self, path: Path):
        self.header, self.data = read_recording(path)

    def col(self, name: str, t0: float, t1: float):
        t = self.data[:, 0]
        sel = (t >= t0) & (t <= t1)
        return t[sel], self.data[sel, self.header.index(name)]


def _png(fig) -> str:
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    import matplotlib.pyplot as plt

    plt.close(fig)
    return f'<img alt="plot" src="data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}">'


def _trace_plot(plt, rec: _Recording, tr: dict) -> str:
    t0, t1 = tr["start_s"], tr["start_s"] + tr["duration_s"]
    t, v = rec.col("speed_kmh", t0, t1)
    _, target = rec.col("target_speed_kmh", t0, t1)
    fig, ax = plt.subplots(figsize=(11, 3.4))
    ax.fill_between(t - t0, target - 2.0, target + 2.0, color="#9ecae1", alpha=0.5, label="target +- 2 km/h")
    ax.plot(t - t0, target, color="#3182bd", linewidth=0.8, label="target")
    ax.plot(t - t0, v, color="#e6550d", linewidth=0.8, label="driven")
    for name, color in (("wltp", "#b00020"), ("epa", "#7b3294")):
        for x in tr["windows"][name]["list"]:
            ax.axvspan(x["start_s"], x["end_s"], color=color, alpha=0.25)
    ax.set_xlabel("trace time, s")
    ax.set_ylabel("km/h")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{tr['cycle']}: speed against target (violations shaded)", fontsize=10)
    return _png(fig)


def _coastdown_plot(plt, cdn: dict, mass_kg: float) -> str:
    v, fm, ft = [], [], []
    for b in cdn["bands"]:
        if b["t_measured_s"]:
            dv = (b["v_high_kmh"] - b["v_low_kmh"]) / 3.6
            v.append(0.5 * (b["v_high_kmh"] + b["v_low_kmh"]))
            fm.append(mass_kg * dv / b["t_measured_s"])
            ft.append(mass_kg * dv / b["t_target_s"])
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    ax.plot(v, ft, "o-", color="#3182bd", label="target (band mean)")
    ax.plot(v, fm, "x", color="#e6550d", markersize=8, label="measured (band mean)")
    fit = cdn.get("fit")
    if fit and v:
        vv = np.linspace(min(v), max(v), 100)
        ax.plot(vv, fit["f0_N"] + fit["f1_N_per_kmh"] * vv + fit["f2_N_per_kmh2"] * vv * vv, color="#e6550d",
                linewidth=0.8, label="fit")
    ax.set_xlabel("km/h")
    ax.set_ylabel("N")
    ax.legend(fontsize=8)
    ax.set_title(f"coastdown {cdn['index']}: road-load force", fontsize=10)
    return _png(fig)


def _wheels_plot(plt, rec: _Recording, t0: float, t1: float) -> str:
    fig, ax = plt.subplots(figsize=(11, 3.2))
    for name in rec.header:
        if name.startswith(("wheel_speed_", "roller_speed_")):
            t, y = rec.col(name, t0, t1)
            ax.plot(t, y, linewidth=0.8, label=name, linestyle="-" if name.startswith("wheel") else "--")
    t, y = rec.col("speed_kmh", t0, t1)
    ax.plot(t, y, color="k", linewidth=1.0, label="speed_kmh")
    ax.set_xlabel("run time, s")
    ax.set_ylabel("km/h")
    ax.legend(fontsize=7, ncol=3)
    ax.set_title("per-wheel speeds", fontsize=10)
    return _png(fig)


def _calibration_plot(plt, cal: dict) -> str:
    v = [p["speed_kmh"] for p in cal["points"]]
    f = [p["loss_N"] for p in cal["points"]]
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    ax.plot(v, f, "x", color="#e6550d", label="measured")
    vv = np.linspace(min(v), max(v), 100)
    ax.plot(vv, cal["f0_N"] + cal["f1_N_per_kmh"] * vv + cal["f2_N_per_kmh2"] * vv * vv, label="calibrated F_p(v)")
    ax.set_xlabel("km/h")
    ax.set_ylabel("N")
    ax.legend(fontsize=8)
    ax.set_title(f"parasitic loss, {cal['mode']}", fontsize=10)
    return _png(fig)


def html_report(run_dir: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = json.loads((run_dir / "result.json").read_text(encoding="utf-8"))
    rec = _Recording(run_dir / "recording.csv")
    name = r["sequence"].get("name") or r["sequence"]["path"]
    veh = r.get("vehicle") or {}
    mass = veh.get("effective_mass_kg", 0.0)
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{_e(name)}</title><style>{_CSS}</style>"
             "</head><body>", f"<h1>{_e(name)}</h1>",
             f"<p>verdict: {_verdict(r['verdict'])}{' &mdash; ' + _e(r['reason']) if r['reason'] else ''}</p>",
             _table(["vehicle", "bench", "control", "road load", "timestep", "seed", "duration"],
                    [[_e(veh.get("name", "none (unloaded rollers)")), _e(r["bench"]["name"]),
                      _e(r["settings"]["control"]), _e(r["settings"]["road_load"]),
                      f"{r['settings']['timestep_s'] * 1e3:g} ms", _e(r["settings"]["seed"]),
                      f"{r['duration_s']:.1f} s"]]),
             "<h2>Steps</h2>",
             _table(["step", "verdict", "start s", "end s", "message"],
                    [[_e(s["name"]), _verdict(s["verdict"]), _num(s["start_s"], ".2f"), _num(s["end_s"], ".2f"),
                      _e(s["message"])] for s in r["steps"]])]
    for s in r["steps"]:
        if s["verdict"] == "skipped":
            continue
        parts.append(f"<h2>Step {_e(s['name'])}: {_verdict(s['verdict'])}</h2>")
        if s["criteria"]:
            parts.append(_table(["criterion", "expected", "actual", "at s", "verdict", "message"],
                                [[_e(c["name"]), _e(c["expected"]), f"{_num(c['actual'])} {_e(c['unit'])}",
                                  _num(c["time_s"], ".2f"), _verdict(c["verdict"]), _e(c["message"])]
                                 for c in s["criteria"]]))
        for tr in s["traces"]:
            parts.append(_trace_plot(plt, rec, tr))
        for cdn in s["coastdowns"]:
            note = " (superseded by a new dyno setting)" if cdn.get("superseded") else ""
            parts.append(f"<h3>Coastdown {cdn['index']}{note}</h3>")
            parts.append(_table(["band km/h", "t target s", "t measured s", "error %", "tolerance %", "verdict"],
                                [[f"{b['v_high_kmh']:.0f}-{b['v_low_kmh']:.0f}", _num(b["t_target_s"], ".3f"),
                                  _num(b["t_measured_s"], ".3f"), _num(b["error_pct"], "+.2f"),
                                  _num(b["tolerance_pct"], "g"), _verdict(b["verdict"])] for b in cdn["bands"]]))
            if mass:
                parts.append(_coastdown_plot(plt, cdn, mass))
        if any(h.startswith("wheel_speed_") for h in rec.header) and s["start_s"] is not None:
            parts.append(_wheels_plot(plt, rec, s["start_s"], s["end_s"]))
        proc = s.get("procedures") or {}
        if "calibration" in proc:
            parts.append(_calibration_plot(plt, proc["calibration"]))
        if "iterations" in proc:
            parts.append("<h3>Passes of the repeat until</h3>" + _table(
                ["pass", "coastdown", "dyno set f0 / f1 / f2", "band error %", "force error N", "precision %", "met"],
                [[_e(i["pass"]), _e(i["coastdown"]),
                  f"{i['dyno_set']['f0_N']:.2f} / {i['dyno_set']['f1_N_per_kmh']:.4f} / "
                  f"{i['dyno_set']['f2_N_per_kmh2']:.5f}", _num(i["band_error_pct"], ".3f"),
                  _num(i["force_error_N"], ".2f"), _num(i["precision_pct"], ".4f"),
                  _verdict("passed" if i["met"] else "failed")] for i in proc["iterations"]]))
        if "prediction" in proc:
            p = proc["prediction"]
            parts.append(f"<h3>Predicted road load of {_e(p['variant'])}</h3>" + _table(
                ["speed km/h", "predicted N", "truth N", "difference %"],
                [[f"{x['speed_kmh']:g}", f"{x['predicted_N']:.1f}", f"{x['truth_N']:.1f}",
                  f"{x['difference_pct']:+.2f}"] for x in p["speeds"]]))
    if r["monitors"]:
        parts.append("<h2>Monitors</h2>" + _table(
            ["condition", "reaction", "triggered", "first at s"],
            [[_e(m["condition"]), _e(m["reaction"]), _e(m["triggered"]), _num(m["first_time_s"], ".2f")]
             for m in r["monitors"]]))
    parts.append(f"<p class='not'>maneuver {_e(r['maneuver_version'])}, {_e(r['schema'])}</p></body></html>")
    return "\n".join(parts) + "\n"
