"""The merged folder of a batch: batch.json, summary.txt, junit.xml and index.html, written from
the runs' own files (docs/regression.md). Nothing here depends on wall-clock time or on the order
in which runs finished, so the same batch gives the same bytes.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from maneuver.params.overrides import short_name
from maneuver.regress import index as ix
from maneuver.regress.figures import describe, numeric
from maneuver.report.html import _e, _num, _table

SCHEMA = "maneuver.batch/1"
# worst first: the batch's exit code is the worst run's
PERCENTILES = (5, 50, 95)
HIST_BINS = 12


def distribution(values: list[float]) -> dict:
    x = np.asarray(values, dtype=float)
    counts, edges = np.histogram(x, bins=HIST_BINS) if np.ptp(x) > 0 else (np.array([x.size]), np.array([x[0], x[0]]))
    return {"n": int(x.size), "mean": round(float(x.mean()), 9),
            "stdev": round(float(x.std(ddof=1)), 9) if x.size > 1 else 0.0,
            "min": round(float(x.min()), 9), "max": round(float(x.max()), 9),
            **{f"p{p}": round(float(np.percentile(x, p)), 9) for p in PERCENTILES},
            "histogram": {"edges": [round(float(e), 9) for e in edges], "counts": [int(c) for c in counts]}}


def studies(runs: list[dict]) -> list[dict]:
    """Per study: the verdicts of its runs and the distribution of every figure they all have."""
    groups: dict[str, list[dict]] = {}
    for r in runs:
        if r["spec"].get("study"):
            groups.setdefault(r["spec"]["study"], []).append(r)
    out = []
    for sid, members in groups.items():
        # a run that stopped half-way, or never started, has not the figures of a whole run
        judged = [r for r in members if r.get("figures") and r["verdict"] in ("passed", "failed")]
        verdicts: dict[str, int] = {}
        for r in members:
            verdicts[r["verdict"]] = verdicts.get(r["verdict"], 0) + 1
        figs = [numeric(r["figures"]) for r in judged]
        common = [k for k in figs[0] if all(k in f for f in figs)] if figs else []
        out.append({"study": sid, "runs": len(members), "verdicts": verdicts,
                    "parameters": sorted({k for r in members for k, _ in r["spec"]["variation"]}),
                    "figures": {k: distribution([f[k] for f in figs]) for k in common}})
    return out


def summary_rows(runs: list[dict]) -> list[tuple[str, str, str, str, str]]:
    rows = []
    for r in runs:
        s = r["spec"]
        veh = Path(s["vehicle"]).stem if s.get("vehicle") else "(own)"
        param = " ".join(f"{short_name(k)}={v:.6g}" for k, v in s["variation"])
        rows.append((r["id"], veh, param, r["verdict"], r.get("message", "").split("\n")[0]))  # never cut
    return rows


def summary_text(batch: dict) -> str:
    rows = [("run", "vehicle", "parameters", "verdict", "why")] + summary_rows(batch["runs"])
    widths = [max(len(r[i]) for r in rows) if i == 0 else min(60, max(len(r[i]) for r in rows)) for i in range(4)]
    lines = ["  ".join(c.ljust(w)[:w] for c, w in zip(r[:4], widths)) + ("  " + r[4] if r[4] else "") for r in rows]
    counts = ", ".join(f"{n} {v}" for v, n in sorted(batch["counts"].items()))
    lines += ["", f"{len(batch['runs'])} runs: {counts}; verdict: {batch['verdict']}"]
    if batch.get("interrupted"):
        lines.append(f"the batch was {batch['interrupted']}: the runs it had not finished are aborted")
    lines += _baseline_lines(batch.get("baseline"))
    for st in batch["studies"]:
        lines.append(f"study {st['study']}: {st['runs']} runs, varying {', '.join(st['parameters'])}: "
                     + ", ".join(f"{n} {v}" for v, n in sorted(st["verdicts"].items())))
        for k, d in st["figures"].items():
            if not k.startswith("parameter/") and d["stdev"] == 0.0:
                continue  # a figure the study does not move
            lines.append(f"  {k}: mean {d['mean']:.6g}, sd {d['stdev']:.3g}, p5 {d['p5']:.6g}, "
                         f"p50 {d['p50']:.6g}, p95 {d['p95']:.6g}")
    return "\n".join(lines) + "\n"


def _baseline_lines(base: dict | None) -> list[str]:
    if not base:
        return []
    if "skipped" in base:
        return [f"baseline: {base['skipped']}"]
    n = sum(len(d) for d in base["drifts"].values())
    lines = [f"baseline {base['folder']}: {len(base['compared'])} runs compared, "
             f"{len(base['drifts'])} drifted ({n} figures), {len(base['new_runs'])} new"]
    for rid, ds in base["drifts"].items():
        for d in ds:
            lines.append(f"  drift {rid}: {describe(d['figure'])} [{d['figure']}]: {d['old']} -> {d['new']} "
                         f"({d['why']}; tolerance {d['tolerance']})")
    return lines


def _error_suite(r: dict) -> ET.Element:
    suite = ET.Element("testsuite", name=r["id"], tests="1", failures="0", errors="1", skipped="0", time="0")
    case = ET.SubElement(suite, "testcase", classname=r["id"], name="run", time="0")
    ET.SubElement(case, "error", message=r["message"].split("\n")[0], type=r["verdict"]).text = r["message"]
    return suite


def junit_batch(out: Path, batch: dict) -> str:
    """One JUnit file for the batch: each run's own testsuite (named by run id), then the baseline."""
    root = ET.Element("testsuites", name=batch["name"])
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    time_s = 0.0
    for r in batch["runs"]:
        if r["verdict"] == "not applicable":  # a skipped case, with the reason
            suite = ET.Element("testsuite", name=r["id"], tests="1", failures="0", errors="0", skipped="1", time="0")
            case = ET.SubElement(suite, "testcase", classname=r["id"], name="run", time="0")
            ET.SubElement(case, "skipped", message=r["message"].split("\n")[0])
            root.append(suite)
            totals["tests"] += 1
            totals["skipped"] += 1
            continue
        path = out / r["folder"] / "junit.xml" if r["folder"] else None
        if path is not None and path.is_file():
            suite = ET.parse(path).getroot().find("testsuite")
            suite.set("name", r["id"])
            time_s += float(suite.get("time", "0"))
        else:
            suite = _error_suite(r)
        root.append(suite)
        for k in totals:
            totals[k] += int(suite.get(k, "0"))
    base = batch.get("baseline")
    if base and "compared" in base:
        suite = ET.SubElement(root, "testsuite", name="baseline", tests=str(len(base["compared"])),
                              failures=str(len(base["drifts"])), errors="0", skipped="0", time="0")
        for rid in base["compared"]:
            case = ET.SubElement(suite, "testcase", classname="baseline", name=rid, time="0")
            if rid in base["drifts"]:
                text = "\n".join(f"{d['figure']}: {d['old']} -> {d['new']} ({d['why']}; tolerance {d['tolerance']})"
                                 for d in base["drifts"][rid])
                ET.SubElement(case, "failure", message=f"{len(base['drifts'][rid])} figures drifted",
                              type="baseline").text = text
        totals["tests"] += len(base["compared"])
        totals["failures"] += len(base["drifts"])
    for k, v in totals.items():
        root.set(k, str(v))
    root.set("time", f"{time_s:.3f}")
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def index_html(batch: dict, out: Path | None = None, context: dict | None = None, history: dict | None = None) -> str:
    """The morning page (regress/index.py): `out` the batch folder (the runs' check names), `context`
    the date, software version and host, `history` what the results database knows of earlier nights."""
    parts = [ix.header(batch, context), ix.attention(batch, out, history), ix.trends(history)]
    parts += _baseline_html(batch.get("baseline"))
    for st in batch["studies"]:
        parts.append(f"<h2>Study {_e(st['study'])}</h2><p>{st['runs']} runs varying "
                     f"{_e(', '.join(st['parameters']))}: "
                     + _e(", ".join(f"{n} {v}" for v, n in sorted(st["verdicts"].items()))) + "</p>")
        moving = {k: d for k, d in st["figures"].items() if d["stdev"] > 0.0}
        parts.append(_table(["figure", "n", "mean", "sd", "p5", "p50", "p95", "min", "max"],
                            [[_e(describe(k))] + [_num(d[c], ".6g") for c in ("n", "mean", "stdev", "p5", "p50", "p95",
                                                                               "min", "max")] for k, d in moving.items()]))
        shown = [k for k in moving if k.startswith("parameter/") or "/fit/" in k or "/statistics/" in k
                 or "rmsse" in k][:12]
        parts += [ix.histogram(k, moving[k]) for k in shown]
    parts += [ix.not_applicable(batch), ix.runs_table(batch, summary_rows(batch["runs"]))]
    return ix.page(batch, parts)


def _baseline_html(base: dict | None) -> list[str]:
    """The baseline's summary line (its drifts are in the runs that need attention)."""
    if not base:
        return []
    if "skipped" in base:
        return [f"<h2>Baseline</h2><p>{_e(base['skipped'])}</p>"]
    return [f"<h2>Baseline</h2><p>{_e(base['folder'])}: {len(base['compared'])} runs compared, "
            f"{len(base['drifts'])} drifted (their figures are under Needs attention), {len(base['new_runs'])} new"
            + (" &middot; updated" if base.get("updated") else "") + "</p>"]


def write_outputs(out: Path, batch: dict, context: dict | None = None) -> None:
    (out / "batch.json").write_text(json.dumps(batch, indent=1) + "\n", encoding="utf-8")
    (out / "summary.txt").write_text(summary_text(batch), encoding="utf-8")
    (out / "junit.xml").write_text(junit_batch(out, batch), encoding="utf-8")
    write_index(out, batch, context)


def write_index(out: Path, batch: dict, context: dict | None = None, history: dict | None = None) -> None:
    """index.html, written again once the batch is recorded, with what the database knows."""
    (out / "index.html").write_text(index_html(batch, out, context, history), encoding="utf-8")
