"""The event log: one JSON object a line, in simulated time, flushed line by line."""

from __future__ import annotations

import json
from pathlib import Path


class EventLog:
    def __init__(self, path: Path | None):
        self._f = open(path, "w", encoding="utf-8", newline="\n") if path else None

    def emit(self, t_s: float, event: str, **fields) -> None:
        rec = {"t_s": round(t_s, 6), "event": event, **fields}
        if self._f is not None:
            self._f.write(json.dumps(rec, sort_keys=True) + "\n")
            self._f.flush()

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
