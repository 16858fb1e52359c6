"""What report.html reads: a run folder's result.json, events.jsonl and the recording's channels,
and the decimation that keeps a long run's page small."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: the recorded channels the page draws (others stay in recording.csv)
_CHANNELS = ("time_s", "speed_kmh", "set_speed_kmh", "target_speed_kmh", "force_N")
_WHEEL_PREFIXES = ("wheel_speed_", "roller_speed_")

#: buckets per chart: a chart holds at most about two points per bucket, whatever the run's length
COLUMNS = 1500


class RunFolder:
    """A run folder's own files, read once."""

    def __init__(self, run_dir: Path):
        self.dir = run_dir
        self.result = json.loads((run_dir / "result.json").read_text(encoding="utf-8"))
        self.events = _read_events(run_dir / "events.jsonl")
        self.header, self.columns = _read_channels(run_dir / "recording.csv")

    def has(self, name: str) -> bool:
        return name in self.columns

    def window(self, t0: float, t1: float, *names: str) -> list[np.ndarray]:
        """The time axis and the named channels for t0 <= t <= t1."""
        t = self.columns["time_s"]
        a, b = np.searchsorted(t, t0, side="left"), np.searchsorted(t, t1, side="right")
        return [t[a:b]] + [self.columns[n][a:b] for n in names]

    @property
    def wheel_channels(self) -> list[str]:
        return [n for n in self.header if n.startswith(_WHEEL_PREFIXES)]

    @property
    def record_dt_s(self) -> float:
        t = self.columns["time_s"]
        return float(t[1] - t[0]) if len(t) > 1 else 0.1


def _read_events(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # a line cut short by a killed run
            continue
    return out


def _read_channels(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    """The columns the page draws, parsed by numpy's C reader; a last line cut short by a killed run
    is left out."""
    text = path.read_text(encoding="utf-8")
    head, _, body = text.partition("\n")
    header = head.split(",")
    body = body[: body.rfind("\n") + 1]
    wanted = [i for i, n in enumerate(header) if n in _CHANNELS or n.startswith(_WHEEL_PREFIXES)]
    if not body:
        return header, {header[i]: np.zeros(0) for i in wanted}
    data = np.loadtxt(io.StringIO(body), delimiter=",", usecols=wanted, ndmin=2)
    return header, {header[i]: data[:, k] for k, i in enumerate(wanted)}


@dataclass(frozen=True)
class Decimation:
    """Rows kept for a chart: per bucket of the x range the samples where the primary series has
    its minimum and its maximum (so no peak is lost); `None` buckets when nothing is dropped."""

    idx: np.ndarray
    starts: np.ndarray | None = None  # first sample of each bucket
    bucket: np.ndarray | None = None  # bucket of each kept row

    def take(self, y: np.ndarray) -> np.ndarray:
        return y[self.idx]

    def upper(self, y: np.ndarray) -> np.ndarray:
        """An upper bound kept conservative: the bucket's largest value."""
        return y[self.idx] if self.starts is None else np.maximum.reduceat(y, self.starts)[self.bucket]

    def lower(self, y: np.ndarray) -> np.ndarray:
        return y[self.idx] if self.starts is None else np.minimum.reduceat(y, self.starts)[self.bucket]


def decimate(x: np.ndarray, *primaries: np.ndarray, columns: int = COLUMNS) -> Decimation:
    """Keep, per bucket, the samples of each primary series' minimum and maximum (and the ends)."""
    n = len(x)
    if n <= 2 * columns * max(len(primaries), 1):
        return Decimation(np.arange(n))
    edges = np.linspace(x[0], x[-1], columns + 1)
    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, columns - 1)
    starts = np.flatnonzero(np.diff(which, prepend=-1))
    ends = np.append(starts[1:], n) - 1
    keep = [np.array([0, n - 1])]
    for y in primaries:
        order = np.lexsort((y, which))  # by bucket, then by value: each bucket's min first, its max last
        keep += [order[starts], order[ends]]
    idx = np.sort(np.concatenate(keep))
    idx = idx[np.concatenate(([True], np.diff(idx) > 0))]  # unique (np.unique would import numpy.ma)
    return Decimation(idx, starts, np.searchsorted(starts, idx, side="right") - 1)


def rounded(y, digits: int) -> list:
    """A JSON-ready list: rounded floats, None for what is not finite."""
    a = np.round(np.asarray(y, dtype=float), digits)
    out = a.tolist()
    if not np.isfinite(a).all():
        out = [v if np.isfinite(v) else None for v in out]
    return out
