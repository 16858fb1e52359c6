"""report.html: one self-contained page made from a run folder's result.json, recording.csv and
events.jsonl (docs/reports.md). It answers first, then shows why:

1. the verdict and its reason, the counts;
2. the key figures of each step: a coastdown's fitted coefficients per coastdown, their mean +- sd
   against the target, the band forces with the band-time errors as judged; a drive cycle's
   violations of the windows it checks and every SAE J2951 rating, the driven speed inside the
   windows as drawn by the regulations; a shift campaign's statistics; a procedure's outcome;
3. the failures, with expected, actual, unit and time;
4. the events that matter (abort, safety limits, monitor trips);
5. where the energy went: the plant's and the simulated road's ledgers, the run's and each step's;
6. the details: every criterion, band table and violation list, the whole run's channels, the
   monitors, the settings and files.

The charts are interactive (uPlot, vendored in assets/; zoom by dragging) and hold a decimated
copy of the recording, so a long run's page stays small. Nothing heavy is imported: numpy only.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.report.html.charts import Charts
from maneuver.report.html.coastdowns import band_tables, coastdown_figures
from maneuver.report.html.data import RunFolder
from maneuver.report.html.details import criteria_table, details_section, wheels_chart
from maneuver.report.html.energy import energy_section
from maneuver.report.html.findings import answer, events_section, failures
from maneuver.report.html.markup import _CSS, _e, _num, _table, _verdict  # noqa: F401 (the batch index's)
from maneuver.report.html.procedures import calibration_points, procedure_figures, shift_figures, shift_list
from maneuver.report.html.traces import trace_figures, window_lists

__all__ = ["html_report", "_CSS", "_e", "_num", "_table", "_verdict"]

_PAGE_CSS = """header.answer{border-left:.5em solid #777;padding:.2em 1em;margin-bottom:1.2em;background:#fafafa}
header.answer.passed{border-color:#17702a}header.answer.failed,header.answer.aborted{border-color:#b00020}
header.answer h1{margin:.2em 0;font-size:1.5em}.verdict{font-size:1.6em;font-weight:700;margin:.1em 0}
header.passed .verdict{color:#17702a}header.failed .verdict,header.aborted .verdict{color:#b00020}
.reason{font-size:1.1em;margin:.2em 0}.counts,.context{color:#555;margin:.2em 0}nav a{margin-right:1em}
table.key td,table.failures td{font-variant-numeric:tabular-nums}table.key td:first-child{white-space:nowrap}
figure.chart-box{margin:.6em 0 1.4em;border:1px solid #e3e3e3;padding:.4em}figcaption{font-size:.9em;margin-bottom:.3em}
.marks{font-size:.82em;color:#444}.mark{margin-right:1.2em;display:inline-block}
.swatch{display:inline-block;width:1.4em;height:.8em;margin-right:.35em;vertical-align:middle;background:var(--c);opacity:.5}
.swatch.dash{height:0;border-top:2px dashed var(--c);background:none;opacity:1}
.swatch.ring{width:.8em;border:2px solid var(--c);border-radius:50%;background:none;opacity:1}
details{margin:.3em 0}summary{cursor:pointer}h3{margin-top:1.6em}h4{margin:1.2em 0 .3em}"""


def _key_figures(run: RunFolder, step: dict, charts: Charts) -> str:
    out = [f"<h3 id='step-{_e(step['name'])}'>Step {_e(step['name'])}: {_verdict(step['verdict'])} "
           f"<small class='not'>{_num(step['start_s'], '.2f')}-{_num(step['end_s'], '.2f')} s</small></h3>"]
    parts = [coastdown_figures(run, step, charts), trace_figures(run, step, charts), shift_figures(step, charts),
             procedure_figures(step, charts)]
    wheels = wheels_chart(run, step)
    if wheels:
        parts.append(charts.place(wheels))
    n = len(step["criteria"])
    if not any(parts[:4]) and n:  # nothing but signal checks: they are the answer
        parts.append(criteria_table(step))
    elif n:
        bad = sum(c["verdict"] == "failed" for c in step["criteria"])
        parts.append(f"<p>{n} check(s): {_verdict(f'{bad} failed') if bad else _verdict('all passed')}"
                     f" &middot; every check is in the details below.</p>")
    return "".join(out + parts)


def _per_step_details(step: dict) -> str:
    return band_tables(step) + window_lists(step) + shift_list(step) + calibration_points(step)


def html_report(run_dir: Path) -> str:
    run = RunFolder(run_dir)
    r = run.result
    name = r["sequence"].get("name") or r["sequence"]["path"]
    charts = Charts()
    ran = [s for s in r["steps"] if s["verdict"] != "skipped"]
    skipped = [s["name"] for s in r["steps"] if s["verdict"] == "skipped"]
    body = [answer(r, name),
            "<nav><a href='#key-figures'>Key figures</a><a href='#failures'>Failures</a><a href='#events'>Events</a>"
            "<a href='#energy'>Energy</a><a href='#details'>Details</a></nav>",
            "<section id='key-figures'><h2>Key figures</h2>"]
    body += [_key_figures(run, s, charts) for s in ran]
    if skipped:
        body.append(f"<p class='not'>Not run: {_e(', '.join(skipped))}.</p>")
    body += ["</section>", f"<section id='failures'>{failures(r)}</section>",
             f"<section id='events'>{events_section(run.events)}</section>",
             f"<section id='energy'>{energy_section(r)}</section>",
             f"<section id='details'>{details_section(run, charts, _per_step_details)}</section>"]
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{_e(name)}: {_e(r['verdict'])}</title><style>{_CSS}\n{_PAGE_CSS}\n{charts.styles()}</style>"
            "</head><body>\n" + "\n".join(body) + "\n" + charts.scripts()
            + f"\n<p class='not'>maneuver {_e(r['maneuver_version'])}, {_e(r['schema'])}</p></body></html>\n")
