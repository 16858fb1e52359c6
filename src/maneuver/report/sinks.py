"""The files a run writes as it goes, opened for the runner by its caller: events.jsonl and
recording.csv in the run's folder (docs/results.md).

Both are guarded: a file that cannot be written (a full disk, a folder made read-only) never
raises into the run's end. The recording's first failure stops the run the controlled way (a
RunAborted that names the file); the event log's is kept and reported. Either file is cut back to
its last complete line, so neither ends mid-row.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.errors import ManeuverError, RunAborted
from maneuver.model.benches import LAYOUTS, bench_kind
from maneuver.model.signals import RECORDED_ENERGY_PLANT, RECORDED_ENERGY_ROAD, RECORDED_PER_WHEEL
from maneuver.record.sinks import Sinks
from maneuver.report.events import EventLog
from maneuver.report.recording import CsvRecorder


class _Guarded:
    """A file sink whose first OSError is kept (`failed`); it writes nothing after it."""

    def __init__(self, path: Path, open_sink):
        self.path = path
        self.failed: str | None = None
        try:
            self._inner = open_sink()
        except OSError as e:
            raise ManeuverError(f"{path}: cannot write: {e.strerror or e}") from None

    def _fail(self, e: OSError) -> str:
        self.failed = f"{self.path.name} could not be written: {e.strerror or e}"
        self.close()
        return self.failed

    def close(self) -> None:
        inner, self._inner = self._inner, None
        if inner is None:
            return
        try:
            inner.close()
        except OSError as e:
            self.failed = self.failed or f"{self.path.name} could not be written: {e.strerror or e}"
        if self.failed:
            _cut_to_last_line(self.path)


class GuardedRecorder(_Guarded):
    def __init__(self, path: Path, extra=()):
        super().__init__(path, lambda: CsvRecorder(path, extra))
        self.rows = 0

    def write(self, sig) -> None:
        inner = self._inner
        if inner is None:
            return
        try:
            inner.write(sig)
        except OSError as e:
            raise RunAborted(self._fail(e), sig.t_s) from None
        self.rows = inner.rows


class GuardedEvents(_Guarded):
    def __init__(self, path: Path):
        super().__init__(path, lambda: EventLog(path))

    def emit(self, t_s: float, event: str, **fields) -> None:
        inner = self._inner
        if inner is None:
            return
        try:
            inner.emit(t_s, event, **fields)
        except OSError as e:
            self._fail(e)


def _cut_to_last_line(path: Path) -> None:
    """Drop a partial last line (a write cut short), so that the file holds whole lines only."""
    try:
        with path.open("rb+") as f:
            end = pos = f.seek(0, 2)
            keep = 0
            while pos > 0:
                start = max(0, pos - 4096)
                f.seek(start)
                nl = f.read(pos - start).rfind(b"\n")
                if nl >= 0:
                    keep = start + nl + 1
                    break
                pos = start
            if keep != end:
                f.truncate(keep)
    except OSError:
        pass  # nothing more can be done for this file; its failure is reported


def open_sinks(plan, out_dir: Path | None, observer=None) -> Sinks:
    """The event log and the recording in `out_dir` (an existing folder), or no files (None)."""
    if out_dir is None:
        return Sinks(observer=observer)
    extra = RECORDED_PER_WHEEL if LAYOUTS[plan.bench.layout].per_axle else ()
    extra += energy_channels(plan)
    events = GuardedEvents(out_dir / "events.jsonl")
    try:
        recorder = GuardedRecorder(out_dir / "recording.csv", extra)
    except ManeuverError:
        events.close()
        raise
    return Sinks(events, recorder, observer)


def energy_channels(plan) -> tuple:
    """The energy ledgers' channels: the plant's where the bench's physics is modelled (a virtual
    bench), the simulated road's where one body is simulated (not yet the per-wheel road model)."""
    plant = () if bench_kind(plan.bench.kind).real_time else RECORDED_ENERGY_PLANT
    return plant + (() if LAYOUTS[plan.bench.layout].per_axle else RECORDED_ENERGY_ROAD)


def close_sinks(sinks: Sinks) -> list[str]:
    """Flush and close what was opened (safe twice); -> what could not be written, if anything."""
    problems = []
    for sink in (sinks.recorder, sinks.events):
        close = getattr(sink, "close", None)
        if close is not None:
            close()
        if getattr(sink, "failed", None):
            problems.append(sink.failed)
    return problems
