"""Window statistics of a signal check, gathered as the run goes in bounded memory.

Every form of check is decided by the minimum, the maximum or the mean of the signal over its
window ("every sample < L" is "max < L"), so a window keeps only those and when they happened;
"during last T" keeps a ring of the last T seconds.

Compiled with windows.pxd's C types (the per-step path: docs/performance.md). The minimum, the
maximum and the last value keep their Python type (a gear is an int), so results read as before.
"""

from __future__ import annotations

import math
from collections import deque

from maneuver.model import sequence as m


def observe_all(checks: list, t_rel: float, t_abs: float) -> None:
    """Each check's signal now (a record/reading.py Reading) into its window: (reading, window) pairs."""
    for reading, window in checks:
        window.observe(t_rel, t_abs, reading.value())


class WindowStats:
    def __init__(self, window: m.Window, dt: float):
        self.kind = window.kind
        self._first = window.kind == "first"
        self.duration = window.duration.value if window.duration is not None else math.inf
        self.n = 0
        self.total = 0.0
        self.vmin = math.inf
        self.vmax = -math.inf
        self.tmin = self.tmax = self.last = self.tlast = math.nan
        size = int(self.duration / dt) + 2 if self.kind == "last" else 0
        self.ring = deque(maxlen=size) if self.kind == "last" else None  # (t, value) pairs

    def observe(self, t_rel: float, t_abs: float, value: float) -> None:
        if self.ring is not None:
            self.ring.append((t_abs, value))
            return
        self.last, self.tlast = value, t_abs
        if self._first and t_rel > self.duration:
            return
        self._add(value, t_abs)

    def _add(self, value: float, t: float) -> None:
        self.n += 1
        self.total += value
        if value < self.vmin:
            self.vmin, self.tmin = value, t
        if value > self.vmax:
            self.vmax, self.tmax = value, t

    def finish(self) -> None:
        """Fold the ring of a 'last T' window into the statistics."""
        if self.ring is None:
            if self.kind == "end" and self.n:
                self.n, self.total = 1, self.last
                self.vmin = self.vmax = self.last
                self.tmin = self.tmax = self.tlast
            return
        if not self.ring:
            return
        t_end = self.ring[-1][0]
        self.tlast, self.last = t_end, self.ring[-1][1]
        for t, v in self.ring:
            if t >= t_end - self.duration - 1e-9:
                self._add(v, t)
        self.ring = None
