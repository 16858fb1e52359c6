"""The reports of a run folder, written from its result.json, recording and event log; `maneuver
report DIR` writes them again (docs/reports.md)."""

from __future__ import annotations

import json
from pathlib import Path

from maneuver.report.junit import junit_xml


def write_reports(out_dir: Path, mdf: bool = True, html: bool = True) -> list[Path]:
    result = json.loads((out_dir / "result.json").read_text(encoding="utf-8"))
    written = []
    path = out_dir / "junit.xml"
    path.write_text(junit_xml(result), encoding="utf-8")
    written.append(path)
    if html and (out_dir / "recording.csv").is_file():
        from maneuver.report.html import html_report

        path = out_dir / "report.html"
        path.write_text(html_report(out_dir), encoding="utf-8")
        written.append(path)
    if mdf and (out_dir / "recording.csv").is_file() and (out_dir / "events.jsonl").is_file():
        from maneuver.report.mdf import write_mdf4  # asammdf takes a moment to import

        seq = result["sequence"]
        written.append(write_mdf4(out_dir / "recording.csv", out_dir / "events.jsonl", out_dir / "recording.mf4",
                                  seq.get("name") or seq["path"]))
    return written
