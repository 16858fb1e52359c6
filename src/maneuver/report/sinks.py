"""The files a run writes as it goes, opened for the runner by its caller: events.jsonl and
recording.csv in the run's folder (docs/results.md)."""

from __future__ import annotations

from pathlib import Path

from maneuver.model.benches import LAYOUTS
from maneuver.model.signals import RECORDED_PER_WHEEL
from maneuver.report.events import EventLog
from maneuver.report.recording import CsvRecorder
from maneuver.record.sinks import Sinks


def open_sinks(plan, out_dir: Path | None, observer=None) -> Sinks:
    """The event log and the recording in `out_dir` (made if missing), or no files (None)."""
    if out_dir is None:
        return Sinks(observer=observer)
    out_dir.mkdir(parents=True, exist_ok=True)
    extra = RECORDED_PER_WHEEL if LAYOUTS[plan.bench.layout].per_axle else ()
    return Sinks(EventLog(out_dir / "events.jsonl"), CsvRecorder(out_dir / "recording.csv", extra), observer)


def close_sinks(sinks: Sinks) -> None:
    """Flush and close what was opened; safe to call twice."""
    for sink in (sinks.recorder, sinks.events):
        close = getattr(sink, "close", None)
        if close is not None:
            close()
