"""The reports of a run folder, written from its result.json, recording and event log after
result.json, each on its own and best effort: a report that cannot be written loses nothing of the
run, and which ones were written (or why not) is kept in reports.json. `maneuver report DIR` writes
them again (docs/reports.md).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

REPORTS = ("report.html", "junit.xml", "recording.mf4")


def _html(out_dir: Path, result: dict) -> None:
    from maneuver.report.html import html_report

    (out_dir / "report.html").write_text(html_report(out_dir), encoding="utf-8")


def _junit(out_dir: Path, result: dict) -> None:
    from maneuver.report.junit import junit_xml

    (out_dir / "junit.xml").write_text(junit_xml(result), encoding="utf-8")


def _mdf(out_dir: Path, result: dict) -> None:
    from maneuver.report.mdf import write_mdf4  # asammdf takes a moment to import

    seq = result["sequence"]
    write_mdf4(out_dir / "recording.csv", out_dir / "events.jsonl", out_dir / "recording.mf4",
               seq.get("name") or seq["path"])


_WRITERS = {"report.html": _html, "junit.xml": _junit, "recording.mf4": _mdf}
_NEEDS = {"report.html": ("recording.csv",), "junit.xml": (), "recording.mf4": ("recording.csv", "events.jsonl")}


def write_reports(out_dir: Path, wanted=REPORTS, stop=None) -> dict[str, str]:
    """Each wanted report in turn -> {name: "written" or why not}, also written to reports.json.
    `stop` (maneuver.stopping.STOP): once a stop is asked for, the reports not yet begun are not."""
    result = json.loads((out_dir / "result.json").read_text(encoding="utf-8"))
    status: dict[str, str] = {}
    for name in wanted:
        missing = [f for f in _NEEDS[name] if not (out_dir / f).is_file()]
        if stop is not None and stop.reason is not None:
            status[name] = f"not written: {stop.reason}"
        elif missing:
            status[name] = f"not written: no {missing[0]}"
        else:
            try:
                _WRITERS[name](out_dir, result)
                status[name] = "written"
            except Exception as e:  # noqa: BLE001 - a report is derived: nothing of the run is lost
                (out_dir / name).unlink(missing_ok=True)
                status[name] = f"not written: {type(e).__name__}: {e}"
    _write_manifest(out_dir, status)
    return status


def _write_manifest(out_dir: Path, status: dict[str, str]) -> None:
    path = out_dir / "reports.json"
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(json.dumps({"schema": "maneuver.reports/1", "reports": status}, indent=1) + "\n",
                       encoding="utf-8")
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)  # the status is also on the terminal; the run's files are untouched
