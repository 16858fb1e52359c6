"""A coastdown step in report.html: the fitted coefficients per coastdown, their mean +- sd and the
error against the target; the band forces against the target with the band-time errors below them
(what the band-time rule judged); each coastdown's speed against time; the band tables."""

from __future__ import annotations

import numpy as np

from maneuver.report.html.charts import GREY, LIMIT, MEASURED, PALETTE, TARGET, Chart, Charts
from maneuver.report.html.data import RunFolder, rounded
from maneuver.report.html.markup import _e, _num, _table, _verdict, details

COEFS = (("f0_N", "f0", "N", ".2f"), ("f1_N_per_kmh", "f1", "N/(km/h)", ".4f"),
         ("f2_N_per_kmh2", "f2", "N/(km/h)^2", ".5f"))
_UNIT_TO_COEF = {unit: key for key, _, unit, _ in COEFS}


def other_car(result: dict, step: dict) -> str | None:
    """The car on the rollers when `change car` put another one there than the sequence's."""
    car = (step.get("procedures") or {}).get("car")
    return car if car and car != (result.get("vehicle") or {}).get("name") else None


def targets(result: dict, step: dict) -> dict:
    """The target coefficients the step is judged against: its coefficient checks' own, else the
    sequence vehicle's (not for another car, whose target result.json does not hold)."""
    out = {} if other_car(result, step) else dict((result.get("vehicle") or {}).get("target") or {})
    for c in step["criteria"]:
        if c["kind"] == "coefficient" and c["unit"] in _UNIT_TO_COEF and c["expected_value"] is not None:
            out[_UNIT_TO_COEF[c["unit"]]] = c["expected_value"]
    return out


def _fmt_fit(fit: dict | None, terms=None) -> list[str]:
    if not fit:
        return ["no fit (too few bands measured)", "", ""]
    return ["-" if terms and name not in terms else _num(fit.get(key), fmt) for key, name, _, fmt in COEFS]


def _fmt_stat(stat: dict) -> list[str]:
    out = []
    for key, _, _, fmt in COEFS:
        s = stat.get(key) or {}
        out.append("-" if s.get("mean") is None else f"{format(s['mean'], fmt)} &plusmn; {_num(s.get('stdev'), '.2g')}")
    return out


def _band_summary(cdn: dict) -> str:
    if cdn.get("superseded"):
        return "<span class='not'>not judged (superseded)</span>"
    bands = cdn["bands"]
    bad = sum(b["verdict"] in ("failed", "missing") for b in bands)
    judged = sum(b["verdict"] != "not judged" for b in bands)
    if bad:
        return _verdict(f"failed: {bad} of {judged} bands")
    return _verdict(f"passed: {judged} bands") if judged else "<span class='not'>not judged</span>"


def _worst(cdn: dict) -> str:
    errs = [b["error_pct"] for b in cdn["bands"] if b["error_pct"] is not None]
    return f"{max(errs, key=abs):+.3f}" if errs else "-"


def _reference_fit(step: dict) -> tuple[str, dict | None]:
    """What is compared with the target: the mean over the coastdowns, or the one fit; corrected to
    the reference conditions when the step corrects (as its coefficient checks do)."""
    st = step.get("statistics")
    if st:
        src = st.get("fit_corrected") or st["fit"]
        return "mean", {k: (src.get(k) or {}).get("mean") for k, _, _, _ in COEFS}
    fits = [c for c in step["coastdowns"] if not c.get("superseded") and c.get("fit")]
    if not fits:
        return "fit", None
    last = fits[-1]
    return "fit", last.get("fit_corrected") or last["fit"]


def _error_cells(fit: dict | None, target: dict) -> list[str]:
    out = []
    for key, _, _, fmt in COEFS:
        got, want = (fit or {}).get(key), target.get(key)
        if got is None or want is None:
            out.append("-")
            continue
        rel = f" ({100 * (got - want) / abs(want):+.2f} %)" if want else ""
        out.append(f"{format(got - want, '+' + fmt)}{rel}")
    return out


def _checked_row(step: dict) -> list[str]:
    """Per coefficient, the step's checks of it (one per coastdown) and how they ended."""
    cells = []
    for key, _, unit, _ in COEFS:
        mine = [c for c in step["criteria"] if c["kind"] == "coefficient" and c["unit"] == unit]
        if not mine:
            cells.append("<span class='not'>not checked</span>")
            continue
        bad = sum(c["verdict"] != "passed" for c in mine)
        cells.append(f"{_e(mine[0]['expected'])}: " + (_verdict(f"failed {bad} of {len(mine)}") if bad
                                                        else _verdict(f"passed {len(mine)} of {len(mine)}")))
    return ["<b>checked</b>", *cells, "", "", ""]


def coefficient_table(result: dict, step: dict) -> str:
    rows = []
    for c in step["coastdowns"]:
        label = f"coastdown {c['index']}" + (" <span class='not'>(superseded: the dyno setting changed)</span>"
                                             if c.get("superseded") else "")
        fit = c.get("fit")
        rows.append([label, *_fmt_fit(fit, fit and fit.get("terms")), _num(fit and fit["rms_band_time_residual_pct"],
                                                                          ".4f"), _worst(c), _band_summary(c)])
        if c.get("fit_corrected"):
            fc = c["fit_corrected"]
            rows.append([f"&nbsp;&nbsp;corrected to {_e(fc['reference'])}", *_fmt_fit(fc), "", "", ""])
    st = step.get("statistics")
    if st:
        rows.append([f"<b>mean &plusmn; sd</b> ({st['coastdowns']} coastdowns)", *_fmt_stat(st["fit"]), "", "", ""])
        if st.get("fit_corrected"):
            rows.append(["<b>mean &plusmn; sd, corrected</b>", *_fmt_stat(st["fit_corrected"]), "", "", ""])
    target = targets(result, step)
    if target:
        rows.append(["<b>target</b>", *[_num(target.get(k), f) for k, _, _, f in COEFS], "", "", ""])
        what, fit = _reference_fit(step)
        rows.append([f"<b>error</b> ({what} &minus; target)", *_error_cells(fit, target), "", "", ""])
        if any(c["kind"] == "coefficient" for c in step["criteria"]):
            rows.append(_checked_row(step))
    else:
        rows.append(["target", f"not in result.json: another car is on the rollers ({_e(other_car(result, step))})",
                     "", "", "", "", ""])
    head = ["", *[f"{n} {u}" for _, n, u, _ in COEFS], "band-time residual rms %", "worst band error %", "bands"]
    return _table(head, rows, cls="key")


def statistics_lines(step: dict) -> str:
    st = step.get("statistics")
    if not st:
        return ""
    out = []
    if st.get("precision_pct") is not None:
        out.append(f"precision (70/220/EEC, t = {_num(st.get('student_t'), 'g')}): worst band "
                   f"{st['precision_pct']:.4f} %")
    mc = st.get("monte_carlo")
    if mc:
        parts = [f"{name} {format(mc[key]['mean'], fmt)} &plusmn; {_num(mc[key]['stdev'], '.2g')} "
                 f"(95 %: {format(mc[key]['p2_5'], fmt)} .. {format(mc[key]['p97_5'], fmt)})"
                 for key, name, _, fmt in COEFS if key in mc]
        out.append(f"Monte Carlo over {mc['samples']} draws of the band times: " + "; ".join(parts))
    return "".join(f"<p>{x}</p>" for x in out)


def _mid(b: dict) -> float:
    return 0.5 * (b["v_high_kmh"] + b["v_low_kmh"])


def _speeds(step: dict) -> list[float]:
    mids = {_mid(b) for c in step["coastdowns"] for b in c["bands"]}
    return sorted(mids)


def _label(c: dict) -> str:
    return f"coastdown {c['index']}" + (" (superseded)" if c.get("superseded") else "")


def _color(c: dict, k: int) -> str:
    return GREY if c.get("superseded") else PALETTE[k % len(PALETTE)]


def _round(v, digits: int = 4):
    return None if v is None else round(v, digits)


def _per_band(ch: Chart, step: dict, xs: list[float], value) -> None:
    """A series of points per coastdown: value(band) at each band's mid speed."""
    pos = {v: i for i, v in enumerate(xs)}
    for k, c in enumerate(step["coastdowns"]):
        y: list = [None] * len(xs)
        for b in c["bands"]:
            y[pos[_mid(b)]] = _round(value(b))
        ch.add(_label(c), y, _color(c, k), kind="points", size=7)


def _curve(coefs: dict | None, x: np.ndarray):
    if not coefs or any(coefs.get(k) is None for k, _, _, _ in COEFS):
        return None
    return rounded(coefs["f0_N"] + coefs["f1_N_per_kmh"] * x + coefs["f2_N_per_kmh2"] * x * x, 3)


def _band_chart(result: dict, step: dict) -> Chart:
    """Measured against target band forces, m_eff dv / t, over the band mid speed; band times where
    the mass of the car on the rollers is not in result.json."""
    mass = None if other_car(result, step) else (result.get("vehicle") or {}).get("effective_mass_kg")
    if not mass:
        return _band_time_chart(step)
    edges = [v for c in step["coastdowns"] for b in c["bands"] for v in (b["v_low_kmh"], b["v_high_kmh"])]
    xs = sorted(set(_speeds(step)) | set(np.round(np.linspace(min(edges), max(edges), 41), 3).tolist()))
    x = np.array(xs)
    ch = Chart("Band forces: measured against target", "band mid speed, km/h", "N", rounded(x, 3), height=260,
               note="each band's mean force m_eff &Delta;v / t, from the measured band time; the lines are "
                    "F0 + F1 v + F2 v&sup2;")
    target = _curve(targets(result, step), x)
    if target:
        ch.add("target road load", target, TARGET)
    fitted = _curve(_reference_fit(step)[1], x)
    if fitted:
        ch.add("fitted (mean over the coastdowns)" if step.get("statistics") else "fitted", fitted, MEASURED, dash=True)
    _per_band(ch, step, xs, lambda b: b["t_measured_s"] and mass * (b["v_high_kmh"] - b["v_low_kmh"]) / 3.6
              / b["t_measured_s"])
    return ch


def _band_time_chart(step: dict) -> Chart:
    xs = _speeds(step)
    ch = Chart("Band times: measured against target", "band mid speed, km/h", "s", xs, height=260,
               note="band times, not forces: the car on the rollers is not the sequence's, and its mass is not "
                    "in result.json")
    pos = {v: i for i, v in enumerate(xs)}
    y: list = [None] * len(xs)
    for b in step["coastdowns"][0]["bands"]:
        y[pos[_mid(b)]] = b["t_target_s"]
    ch.add("target band time", y, TARGET, span_gaps=True)
    _per_band(ch, step, xs, lambda b: b["t_measured_s"])
    return ch


def _tolerances(ch: Chart, bands: list[dict]) -> list[str]:
    """The tolerance each band was judged by, as dashes over the band; -> the rules."""
    rules: list[str] = []
    for b in bands:
        if b["tolerance_pct"] is None:
            continue
        for sign in (1, -1):
            ch.mark("hseg", LIMIT, x0=b["v_low_kmh"], x1=b["v_high_kmh"], y=sign * b["tolerance_pct"], dash=True)
        if b["rule"] not in rules:
            rules.append(b["rule"])
    tols = [b["tolerance_pct"] for b in bands if b["tolerance_pct"] is not None]
    if tols:
        ch.y_include = (-max(tols), max(tols))
    return rules


def _residual_chart(step: dict) -> Chart:
    mids = _speeds(step)
    ch = Chart("Band-time error: what the band-time checks judged", "band mid speed, km/h", "error, %", mids,
               height=200, note="100 (t_measured &minus; t_target) / t_target per band; the red dashes are the "
               "tolerance each band was judged by (drag up or down to zoom into the errors)")
    _per_band(ch, step, mids, lambda b: b["error_pct"])
    for c in step["coastdowns"]:
        for b in c["bands"]:
            if b["verdict"] == "failed" and not c.get("superseded"):
                ch.mark("ring", LIMIT, x=_mid(b), y=_round(b["error_pct"]))
    judged = next((c for c in step["coastdowns"] if not c.get("superseded")), step["coastdowns"][0])
    rules = _tolerances(ch, judged["bands"])
    ch.mark("hline", GREY, y=0)
    ch.key(LIMIT, "tolerance: " + "; ".join(_e(r) for r in rules) if rules else "no band-time check covers these bands",
           shape="dash")
    if any(m["kind"] == "ring" for m in ch.marks):
        ch.key(LIMIT, "ringed: a band outside its tolerance", shape="ring")
    for c in step["coastdowns"]:
        missing = [f"{b['v_high_kmh']:g}-{b['v_low_kmh']:g}" for b in c["bands"] if b["verdict"] == "missing"]
        if missing:
            ch.key(LIMIT, f"coastdown {c['index']}: {len(missing)} band(s) not measured, counted as failed: "
                          f"{', '.join(missing)} km/h", shape="ring")
    return ch


def _crossing(t: np.ndarray, v: np.ndarray, v1: float) -> float | None:
    below = np.flatnonzero(v <= v1)
    if not len(below):
        return None
    i = int(below[0])
    if i == 0 or v[i - 1] == v[i]:
        return float(t[i])
    return float(t[i - 1] + (t[i] - t[i - 1]) * (v[i - 1] - v1) / (v[i - 1] - v[i]))


def _speed_chart(run: RunFolder, step: dict) -> Chart | None:
    """Every coastdown's speed against the time since it crossed V1, on one grid, with the target's
    band times and the speed ranges each band-time rule applied to."""
    curves = []
    for c in step["coastdowns"]:
        t, v = run.window(c["start_s"], c["end_s"], "speed_kmh")
        t1 = _crossing(t, v, c["bands"][0]["v_high_kmh"]) if c["bands"] and len(t) else None
        if t1 is not None:
            curves.append((c, t - t1, v))
    if not curves:
        return None
    end = max(float(tt[-1]) for _, tt, _ in curves)
    grid = np.arange(-2.0, end + 1e-9, max(run.record_dt_s, (end + 2.0) / 1000))
    ch = Chart("Speed against time, each coastdown from its crossing of V1", "time since V1, s", "km/h",
               rounded(grid, 3), height=280,
               note="the target joins the target band times at the band edges (straight lines between them)")
    first = curves[0][0]["bands"]
    edges_t = np.concatenate(([0.0], np.cumsum([b["t_target_s"] for b in first])))
    edges_v = [first[0]["v_high_kmh"]] + [b["v_low_kmh"] for b in first]
    ty = np.interp(grid, edges_t, edges_v)
    ch.add("target band times", rounded(np.where((grid >= 0) & (grid <= edges_t[-1]), ty, np.nan), 3), TARGET, width=2)
    for k, (c, tt, v) in enumerate(curves):
        y = np.interp(grid, tt, v, left=np.nan, right=np.nan)
        ch.add(_label(c), rounded(y, 2), _color(c, k), width=1)
    _rule_zones(ch, first)
    return ch


def _rule_zones(ch: Chart, bands: list[dict]) -> None:
    zones: dict[str, list[float]] = {}
    for b in bands:
        if b["rule"]:
            z = zones.setdefault(b["rule"], [b["v_low_kmh"], b["v_high_kmh"]])
            z[0], z[1] = min(z[0], b["v_low_kmh"]), max(z[1], b["v_high_kmh"])
    for k, (rule, (lo, hi)) in enumerate(zones.items()):
        color = ("#9ecae1", "#fdd0a2", "#c7e9c0")[k % 3]
        ch.mark("yspan", color, y0=lo, y1=hi, alpha=0.35, label=rule)
        ch.key(color, f"speeds judged by {_e(rule)}")


def coastdown_figures(run: RunFolder, step: dict, charts: Charts) -> str:
    if not step["coastdowns"]:
        return ""
    out = ["<h4>Fitted road load</h4>", coefficient_table(run.result, step), statistics_lines(step),
           charts.group(_band_chart(run.result, step), _residual_chart(step))]
    speed = _speed_chart(run, step)
    if speed:
        out.append(charts.place(speed))
    return "".join(out)


def band_tables(step: dict) -> str:
    out = []
    for c in step["coastdowns"]:
        note = " (superseded by a new dyno setting)" if c.get("superseded") else ""
        amb = c.get("ambient")
        where = f", {amb['temperature_degC']:g} degC, {amb['pressure_kPa']:g} kPa" if amb else ""
        body = _table(["band km/h", "t target s", "t measured s", "error %", "tolerance %", "rule", "verdict"],
                      [[f"{b['v_high_kmh']:g}-{b['v_low_kmh']:g}", _num(b["t_target_s"], ".3f"),
                        _num(b["t_measured_s"], ".3f"), _num(b["error_pct"], "+.3f"), _num(b["tolerance_pct"], "g"),
                        _e(b["rule"] or ""), _verdict(b["verdict"])] for b in c["bands"]])
        out.append(details(f"Coastdown {c['index']}{note}: {_e(c['statement'])}, {c['start_s']:.2f}-{c['end_s']:.2f} s"
                           f"{where}{'' if c['complete'] else ', <b>incomplete</b>'}", body))
    st = step.get("statistics")
    if st:
        out.append(details(f"Band times over the {st['coastdowns']} coastdowns", _table(
            ["band km/h", "n", "mean s", "sd s", "precision %"],
            [[f"{b['v_high_kmh']:g}-{b['v_low_kmh']:g}", _e(b["n"]), _num(b["mean_s"], ".4f"),
              _num(b["stdev_s"], ".2g"), _num(b.get("precision_pct"), ".4f")] for b in st["band_times"]])))
    return "".join(out)
