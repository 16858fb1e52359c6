"""The batch's index.html, the morning page (docs/regression.md): what a lab lead reads first.

1. the verdict, the counts, the date, the software version and the host;
2. the runs that need attention: failing and drifting ones, the new ones first (with the history
   database: not failing the night before), each with its reason in full and, beside it, the input
   files that changed under it; each drift named as a person reads it, in absolute and relative terms;
3. the trends of the key figures over the recorded nights (from the history database);
4. the studies;
5. the "not applicable" pairs, folded into one list;
6. every run.

The history is given as data (`history`: what history/morning.py read from the database) so that
this module never imports the database; without it the page says how to get trends. Reasons are
never cut: the cells wrap.
"""

from __future__ import annotations

import json
from pathlib import Path

from maneuver.regress.figures import check_names, describe
from maneuver.report.html import _CSS, _e, _num, _table, _verdict

FAILING = ("failed", "aborted", "error")
_CSS_INDEX = """td{overflow-wrap:break-word;white-space:normal;vertical-align:top}td:first-child{white-space:nowrap}
header.answer{border-left:.5em solid #777;padding:.2em 1em;margin-bottom:1.2em;background:#fafafa}
header.answer.passed{border-color:#17702a}header.answer.failed,header.answer.aborted,header.answer.error,
header.answer.drifted{border-color:#b00020}.verdict{font-size:1.6em;font-weight:700;margin:.1em 0}
header.passed .verdict{color:#17702a}header.failed .verdict,header.aborted .verdict,header.error .verdict,
header.drifted .verdict{color:#b00020}.context,.counts{color:#555;margin:.2em 0}.new{color:#b00020;font-weight:700}
.drifted{color:#b36b00;font-weight:600}table.drifts td{font-size:.85em}svg.spark{vertical-align:middle}svg.hist{margin:.4em .4em .4em 0;border:1px solid #ddd}
nav a{margin-right:1em}"""


def _first_line(message: str | None) -> str:
    """A record's reason: its first line, whole (the rest is a checker's source excerpt)."""
    return (message or "").split("\n")[0]


def _run_link(r: dict) -> str:
    return f"<a href='{_e(r['folder'])}/report.html'>{_e(r['id'])}</a>" if r.get("report") else _e(r["id"])


def _result_of(out: Path | None, r: dict) -> dict | None:
    if out is None or not r.get("folder"):
        return None
    try:
        return json.loads((out / r["folder"] / "result.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _checks_of(result: dict | None) -> dict[str, str]:
    """The run's criterion names (a drift of `check3/actual` is named by its check)."""
    return check_names(result) if result else {}


def _why_failed(r: dict, result: dict | None) -> str:
    """A failing run's reason, whole: the run's, then each failed check with what it expected and found."""
    lines = [_e(_first_line(r.get("message")))]
    for s in (result or {}).get("steps") or []:
        for c in s.get("criteria") or []:
            if c.get("verdict") == "failed":
                lines.append(f"<small>{_e(s['name'])}: {_e(c['name'].removeprefix('check '))}: "
                             f"{_e(c.get('message'))}</small>")
    return "<br>".join(lines)


def _change_cells(d: dict) -> list[str]:
    """The change in absolute and relative terms; a figure that grew from almost nothing (a band
    error of 0.03 % that became 4 %) by its factor, not by ten thousand per cent."""
    change, pct = d.get("change"), d.get("change_pct")
    if change is None:
        return [_e(d["why"]), "-"]
    if pct is None:
        rel = "-"
    elif abs(pct) >= 1000.0 and d["old"]:
        rel = f"x{d['new'] / d['old']:.3g}"
    else:
        rel = f"{pct:+.3g} %"
    return [f"{change:+.6g}", rel]


def _shown_drifts(ds: list[dict]) -> list[dict]:
    """The drifts a person acts on: the figures, not the verdicts (the run's row says it failed)."""
    return [d for d in ds if not (d["figure"] == "verdict" or d["figure"].endswith("/verdict"))]


def _drift_table(ds: list[dict], checks: dict[str, str]) -> str:
    rows = [[_e(describe(d["figure"], checks)), _e(d["old"]), _e(d["new"]), *_change_cells(d), _e(d["tolerance"])]
            for d in ds]
    return _table(["figure", "baseline", "now", "change", "change %", "tolerance"], rows, cls="drifts")


def _since(failing: bool, h: dict, history: dict | None) -> tuple[bool, str]:
    """-> (new since the night before, the 'since' cell)."""
    new = failing and history is not None and h.get("previous_verdict") not in FAILING
    if new:
        was = f" (was {_e(h['previous_verdict'])})" if h.get("previous_verdict") else " (not in the night before)"
        return True, "<span class='new'>new</span>" + was
    return False, _e(h.get("since") or ("" if history is not None else "-"))


def _why(r: dict, failing: bool, ds: list[dict], from_baseline: bool, result: dict | None) -> str:
    why = _why_failed(r, result) if failing else ""
    if ds:
        since_what = "the baseline" if from_baseline else "the night before"
        why += (("<br>" if why else "") + f"<span class='drifted'>{len(ds)} figure(s) drifted from {since_what}"
                "</span>" + _drift_table(ds, _checks_of(result)))
    return why


def _inputs(h: dict, history: dict | None) -> str:
    """The input files that changed under a run since the night before, or what else did."""
    changed = h.get("changed_inputs") or []
    return "<br>".join(_e(c) for c in changed) or _e(h.get("cause") or ("-" if history is not None else ""))


def _attention_rows(batch: dict, out: Path | None, history: dict | None) -> list[tuple[int, list[str]]]:
    """(order, cells) of every failing or drifting run: new failures first, then the runs whose inputs
    changed, then the others."""
    drifts = (batch.get("baseline") or {}).get("drifts") or {}
    nightly = (history or {}).get("drifts") or {}
    hist = (history or {}).get("runs") or {}
    rows = []
    for r in batch["runs"]:
        rid = r["id"]
        ds = _shown_drifts(drifts.get(rid) or nightly.get(rid) or [])
        failing = r["verdict"] in FAILING
        if not failing and not ds:
            continue
        h = hist.get(rid) or {}
        new, since = _since(failing, h, history)
        changed = h.get("changed_inputs") or []
        verdict = _verdict(r["verdict"]) + (" <span class='drifted'>drifted</span>" if ds else "")
        why = _why(r, failing, ds, rid in drifts, _result_of(out, r))
        rows.append((0 if new else (1 if changed else 2), [_run_link(r), verdict, since, why, _inputs(h, history)]))
    return sorted(rows, key=lambda x: x[0])


def _fixed(batch: dict, history: dict | None) -> str:
    """The runs that failed the night before and pass now."""
    hist = (history or {}).get("runs") or {}
    fixed = [r for r in batch["runs"] if r["verdict"] == "passed"
             and (hist.get(r["id"]) or {}).get("previous_verdict") in FAILING]
    if not fixed:
        return ""
    return ("<p class='passed'>Fixed since the night before: " + ", ".join(
        f"{_run_link(r)} (was {_e(hist[r['id']]['previous_verdict'])})" for r in fixed) + "</p>")


def attention(batch: dict, out: Path | None, history: dict | None) -> str:
    rows = _attention_rows(batch, out, history)
    if not rows:
        return "<section id='attention'><h2>Needs attention</h2><p class='passed'>Nothing: every run that applies " \
               "passed" + (", and no figure drifted" if batch.get("baseline") else "") + ".</p>" + \
               _fixed(batch, history) + "</section>"
    return (f"<section id='attention'><h2>Needs attention ({len(rows)})</h2>"
            + _table(["run", "verdict", "since", "why", "inputs changed since the night before"],
                     [cells for _, cells in rows], cls="attention") + _fixed(batch, history) + "</section>")


def _spark(points: list[list]) -> str:
    """A trend as a small line, oldest left, no script (an inline SVG)."""
    vals = [p[1] for p in points if isinstance(p[1], (int, float))]
    if len(vals) < 2:
        return ""
    lo, hi = min(vals), max(vals)
    span = (hi - lo) or 1.0
    w, h = 160, 28
    xs = [4 + i * (w - 8) / (len(vals) - 1) for i in range(len(vals))]
    ys = [h - 4 - (v - lo) / span * (h - 8) for v in vals]
    pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs, ys))
    return (f"<svg class='spark' width='{w}' height='{h}' role='img'><polyline fill='none' stroke='#3182bd' "
            f"stroke-width='1.5' points='{pts}'/><circle cx='{xs[-1]:.1f}' cy='{ys[-1]:.1f}' r='2.5' fill='#e6550d'/>"
            "</svg>")


def histogram(name: str, d: dict) -> str:
    """A study figure's distribution as bars, its mean as a line, no script (an inline SVG; a bar's
    tooltip gives its bin and count). Written as text, so the same figures give the same bytes."""
    edges, counts = d["histogram"]["edges"], d["histogram"]["counts"]
    w, h, left, right, top, bottom = 380, 210, 38, 12, 22, 34
    pw, ph = w - left - right, h - top - bottom
    lo, hi = edges[0], edges[-1]
    if hi == lo:  # every sample the same: one bar, a percent of the value wide
        half = abs(lo) * 0.01 or 0.01
        lo, hi = lo - 2 * half, hi + 2 * half
        bins = [(edges[0] - half, edges[0] + half, sum(counts))]  # (edges rounded together: all in one bar)
    else:
        bins = list(zip(edges[:-1], edges[1:], counts))
    top_count = max(counts) or 1

    def x(v: float) -> float:
        return left + (v - lo) / (hi - lo) * pw

    bars = "".join(f"<rect x='{x(a):.1f}' y='{top + ph - c / top_count * ph:.1f}' width='{x(b) - x(a):.1f}' "
                   f"height='{c / top_count * ph:.1f}' fill='#9ecae1' stroke='#3182bd'><title>{a:.6g} to {b:.6g}: "
                   f"{c}</title></rect>" for a, b, c in bins)
    mx = x(d["mean"])
    axis = (f"<line x1='{left}' y1='{top + ph}' x2='{left + pw}' y2='{top + ph}' stroke='#555'/>"
            f"<text x='{left}' y='{h - 18}' text-anchor='start'>{lo:.6g}</text>"
            f"<text x='{left + pw}' y='{h - 18}' text-anchor='end'>{hi:.6g}</text>"
            f"<text x='{mx:.1f}' y='{h - 4}' text-anchor='middle' fill='#e6550d'>mean {d['mean']:.6g}</text>"
            f"<text x='{left - 4}' y='{top + 4}' text-anchor='end'>{top_count}</text>"
            f"<text x='{left - 4}' y='{top + ph}' text-anchor='end'>0</text>")
    return (f"<svg class='hist' width='{w}' height='{h}' role='img' font-size='10' font-family='sans-serif'>"
            f"<title>{_e(name)}</title><text x='{w / 2:.0f}' y='13' text-anchor='middle'>{_e(name)}</text>{bars}"
            f"<line x1='{mx:.1f}' y1='{top}' x2='{mx:.1f}' y2='{top + ph}' stroke='#e6550d'/>{axis}</svg>")


def trends(history: dict | None) -> str:
    head = "<section id='trends'><h2>Trends over the recorded nights</h2>"
    if history is None:
        return head + ("<p class='not'>No results database was read for this page: record the batches "
                       "(`maneuver regress` does by default; `--db PATH`) and the trends of the key figures "
                       "appear here.</p></section>")
    series = history.get("trends") or []
    nights = history.get("nights", 0)
    if not series:
        return head + f"<p class='not'>{nights} night(s) recorded: a trend needs two.</p></section>"
    rows = []
    for s in series:
        vals = [p[1] for p in s["points"] if isinstance(p[1], (int, float))]
        first, last = (vals[0], vals[-1]) if vals else (None, None)
        change = "-" if first is None else f"{last - first:+.4g}" + (f" ({(last - first) / abs(first) * 100:+.2g} %)"
                                                                     if first else "")
        rows.append([_e(s["run"]), _e(describe(s["figure"])), _spark(s["points"]), _num(first, ".6g"),
                     _num(last, ".6g"), change, str(len(vals))])
    return head + (f"<p>{nights} nights recorded, from {_e(history.get('first', ''))} to {_e(history.get('last', ''))}"
                   f"; the key figures of every run (the runs that need attention first).</p>"
                   + _table(["run", "figure", "over the nights", "first", "last", "change", "nights"], rows)
                   + "</section>")


def not_applicable(batch: dict) -> str:
    na = [r for r in batch["runs"] if r["verdict"] == "not applicable"]
    if not na:
        return ""
    rows = [[_e(r["id"]), _e(_first_line(r.get("message")))] for r in na]
    return (f"<section id='not-applicable'><details><summary><b>Not applicable: {len(na)} sequence-vehicle "
            "pairs</b> (the checker's reason for each; nothing ran)</summary>"
            + _table(["pair", "why it does not apply"], rows) + "</details></section>")


def header(batch: dict, context: dict | None) -> str:
    v = batch["verdict"]
    counts = batch["counts"]
    applicable = sum(n for k, n in counts.items() if k != "not applicable")
    parts = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()) if k != "not applicable")
    na = counts.get("not applicable", 0)
    ctx = context or {}
    when = " &middot; ".join(_e(x) for x in (ctx.get("date"), f"maneuver {ctx['version']}" if ctx.get("version") else None,
                                              f"host {ctx['host']}" if ctx.get("host") else None) if x)
    base = batch.get("baseline") or {}
    drifted = len(base.get("drifts") or {})
    return (f"<header class='answer {_e(v)}'><h1>{_e(batch['name'])}</h1><p class='verdict'>{_e(v.upper())}</p>"
            f"<p class='counts'>{applicable} runs: {_e(parts)}" + (f"; {drifted} drifted from the baseline" if drifted
                                                                  else "")
            + (f"; {na} pairs not applicable" if na else "") + "</p>"
            + (f"<p class='context'>{when}</p>" if when else "") + "</header>"
            "<nav><a href='#attention'>Needs attention</a><a href='#trends'>Trends</a><a href='#runs'>All runs</a></nav>")


def runs_table(batch: dict, rows: list[tuple[str, str, str, str, str]]) -> str:
    cells = [[_run_link(r), _e(veh), _e(param), _verdict(verdict), _e(why)]
             for r, (rid, veh, param, verdict, why) in zip(batch["runs"], rows) if verdict != "not applicable"]
    return "<section id='runs'><h2>All runs</h2>" + _table(["run", "vehicle", "parameters", "verdict", "why"], cells) \
        + "</section>"


def page(batch: dict, body: list[str]) -> str:
    return (f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{_e(batch['name'])}: "
            f"{_e(batch['verdict'])}</title><style>{_CSS}\n{_CSS_INDEX}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
