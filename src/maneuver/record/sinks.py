"""Where a run's facts go as it runs: the event log, the recorder and the observer of snapshots.

The runner is handed them by its caller, which opens and closes them (report/sinks.py for the files
of a run folder). Without one, a run keeps nothing: the null sinks below.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field


class NullEvents:
    """An event log that keeps nothing."""

    def emit(self, t_s: float, event: str, **fields) -> None:
        pass


class NullRecorder:
    """A recorder that keeps nothing."""

    rows = 0

    def write(self, sig) -> None:
        pass


@dataclass
class Sinks:
    """`events.emit(t_s, event, **fields)`, `recorder.write(signals)` and `recorder.rows`, and an
    observer called with a Snapshot (record/snapshot.py) a few times per simulated second."""

    events: object = field(default_factory=NullEvents)
    recorder: object = field(default_factory=NullRecorder)
    observer: Callable | None = None
