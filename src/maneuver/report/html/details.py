"""The details at the bottom of report.html: the settings, the steps, every criterion, the run's
channels against run time, the per-wheel speeds, the monitors and the files."""

from __future__ import annotations

from maneuver.report.html.charts import GREY, LIMIT, MEASURED, PALETTE, TARGET, Chart, Charts
from maneuver.report.html.data import RunFolder, decimate, rounded
from maneuver.report.html.findings import notable_events
from maneuver.report.html.markup import _e, _num, _table, _verdict

_WHEEL_COLUMNS = 400  # buckets for the per-wheel chart: its 8 series each keep their peaks
_OVERVIEW_COLUMNS = 1000  # the whole run's chart keeps the speed's and the force's peaks


def _coefs(d: dict | None) -> str:
    if not d:
        return "-"
    return f"{d['f0_N']:.2f} / {d['f1_N_per_kmh']:.4f} / {d['f2_N_per_kmh2']:.5f}"


def settings(result: dict) -> str:
    st, veh, bench = result["settings"], result.get("vehicle") or {}, result["bench"]
    timing = result.get("timing") or {}
    rows = [
        ["sequence", f"{_e(result['sequence'].get('name') or '')} ({_e(result['sequence']['path'])})"],
        ["vehicle", f"{_e(veh.get('name', 'none (unloaded rollers)'))} ({_e(veh.get('path', ''))})"],
        ["test mass, effective mass", f"{_num(veh.get('test_mass_kg'), 'g')} kg, {_num(veh.get('effective_mass_kg'), 'g')} kg"
         if veh else "-"],
        ["target f0 / f1 / f2", _coefs(veh.get("target"))],
        ["dyno set f0 / f1 / f2 (start, end)", f"{_coefs(veh.get('dyno_set'))}; "
                                               f"{_coefs((result.get('bench_state') or {}).get('dyno_set'))}"],
        ["bench", f"{_e(bench['name'])} ({_e(bench['ref'])}, {_e(bench['kind'])}, {_e(bench['layout'])})"],
        ["control, road load", f"{_e(st['control'])}, {_e(st['road_load'])}"],
        ["control step, physics step", f"{st['timestep_s'] * 1e3:g} ms, {st['physics_step_s'] * 1e3:g} ms"],
        ["recording", f"{st['record_hz_actual']:g} Hz (asked {st['record_hz']:g} Hz)"],
        ["load-cell noise, seed", f"{'on' if st['load_cell_noise'] else 'off'}, {_e(st['seed'])}"],
        ["calibration", _e(st.get("calibration") or "the bench file's")],
        ["pacing", "real time" if timing.get("paced") else "not paced (as fast as it runs)"],
    ]
    if result.get("bus"):
        rows.append(["CAN frames", ", ".join(f"{k} {v}" for k, v in result["bus"].items())])
    return "<h3>Settings</h3><table>" + "".join(f"<tr><th>{_e(k)}</th><td>{v}</td></tr>" for k, v in rows) + "</table>"


def steps_table(result: dict) -> str:
    return "<h3>Steps</h3>" + _table(
        ["step", "verdict", "start s", "end s", "message"],
        [[_e(s["name"]), _verdict(s["verdict"]), _num(s["start_s"], ".2f"), _num(s["end_s"], ".2f"), _e(s["message"])]
         for s in result["steps"]])


def criteria_table(step: dict) -> str:
    if not step["criteria"]:
        return "<p class='not'>No checks in this step.</p>"
    return _table(["check", "kind", "expected", "actual", "at s", "verdict", "message"],
                  [[_e(c["name"]), _e(c["kind"]), _e(c["expected"]), f"{_num(c['actual'], '.6g')} {_e(c['unit'])}",
                    _num(c["time_s"], ".2f"), _verdict(c["verdict"]), _e(c["message"])] for c in step["criteria"]])


def overview_chart(run: RunFolder) -> Chart | None:
    """The whole run: speeds and force against run time, the steps and the events that matter."""
    t, v, setv, target, force = run.window(0.0, float("inf"), "speed_kmh", "set_speed_kmh", "target_speed_kmh",
                                           "force_N")
    if len(t) < 2:
        return None
    dec = decimate(t, v, force, columns=_OVERVIEW_COLUMNS)
    ch = Chart("The whole run: speed and force against run time", "run time, s", "km/h", rounded(dec.take(t), 2),
               height=260, y2_label="force, N", note="dashed lines: the steps' starts; red: the events that matter")
    ch.add("speed", rounded(dec.take(v), 2), MEASURED, width=1.2)
    ch.add("set speed", rounded(dec.take(setv), 2), GREY, width=0.8, dash=True)
    if (target != 0).any():
        ch.add("target speed (robot)", rounded(dec.take(target), 2), TARGET, width=1)
    ch.add("force, N", rounded(dec.take(force), 1), "#31a354", width=0.8, scale="y2")
    row = 0
    for e in run.events:
        if e["event"] == "step_start":
            ch.mark("vline", GREY, x=e["t_s"], label=e["step"], row=row)
            row = (row + 1) % 3
    at: dict[float, list[str]] = {}
    for e in notable_events(run.events):
        at.setdefault(e["t_s"], []).append(e["event"])
    for t_s, names in at.items():
        ch.mark("vline", LIMIT, x=t_s, label=", ".join(dict.fromkeys(names)), row=3)
    return ch


def wheels_chart(run: RunFolder, step: dict) -> Chart | None:
    names = run.wheel_channels
    if not names or step["start_s"] is None:
        return None
    cols = run.window(step["start_s"], step["end_s"], "speed_kmh", *names)
    t, v, wheels = cols[0], cols[1], cols[2:]
    if len(t) < 2:
        return None
    dec = decimate(t, *wheels, columns=_WHEEL_COLUMNS)
    ch = Chart(f"Step {step['name']}: wheel and roller speeds", "run time, s", "km/h", rounded(dec.take(t), 2),
               height=260, note="solid: the virtual wheels, dashed: the rollers under them")
    for k, (name, y) in enumerate(zip(names, wheels)):
        ch.add(name, rounded(dec.take(y), 3), PALETTE[(k % 4) + 1], width=1, dash=name.startswith("roller"))
    ch.add("speed_kmh (the car)", rounded(dec.take(v), 3), "#000000", width=1.4)
    return ch


def monitors(result: dict) -> str:
    if not result["monitors"]:
        return "<h3>Monitors</h3><p class='not'>None.</p>"
    return "<h3>Monitors</h3>" + _table(
        ["line", "condition", "reaction", "triggered", "first at s"],
        [[_e(m.get("line", "")), _e(m["condition"]), _e(m["reaction"]), _e(m["triggered"]),
          _num(m["first_time_s"], ".2f")] for m in result["monitors"]])


def files(result: dict, run: RunFolder) -> str:
    f = result["files"]
    rows = [["result.json", f"schema {_e(result['schema'])}, written by maneuver {_e(result['maneuver_version'])}"],
            [_e(f["recording"]), f"{f['recording_rows']} rows, {len(run.header)} channels"],
            [_e(f["events"]), f"{len(run.events)} events"]]
    return ("<h3>Files</h3>" + _table(["file", ""], rows)
            + "<p class='not'>This page was written from these three files alone (<code>maneuver report DIR</code> "
              "writes it again); its charts hold a decimated copy of the recording: per bucket of the time axis, "
              "the samples of the minimum and the maximum.</p>")


def details_section(run: RunFolder, charts: Charts, per_step) -> str:
    """`per_step(step)`: the step-kind tables (band tables, window lists, shift list)."""
    r = run.result
    out = ["<h2>Details</h2>", settings(r), steps_table(r)]
    ov = overview_chart(run)
    if ov:
        out.append(charts.place(ov))
    for s in r["steps"]:
        if s["verdict"] == "skipped":
            continue
        out.append(f"<h3>Step {_e(s['name'])}: every check</h3>" + criteria_table(s) + per_step(s))
    out += [monitors(r), files(r, run)]
    return "".join(out)
