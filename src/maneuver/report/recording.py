"""Recorded channels, written as the run goes (memory does not grow with run length).

CSV with a header of channel names carrying their units. Rows are formatted with a fixed number of
decimals per channel, so the same run gives the same bytes.
"""

from __future__ import annotations

import csv
import io
import operator
from pathlib import Path

from maneuver.model.signals import RECORDED
from maneuver.record.decimals import row_formatter
from maneuver.record.signals import Signals

FLUSH_EVERY_S = 1.0  # at most a second of samples is ever unwritten (a run killed with SIGKILL)
# the decimals of RECORDED's columns (negative: an integer, as "%s")
_PLACES = (3, 5, 5, 3, 3, 6, -1, 5, 3, 3, 3, 1)


def _tuple_of(attrs: list[str]):
    """A reader of these (dotted) attributes of the signals, always as a tuple."""
    if len(attrs) > 1:
        return operator.attrgetter(*attrs)
    if attrs:
        one = operator.attrgetter(attrs[0])
        return lambda sig: (one(sig),)
    return lambda sig: ()


class CsvRecorder:
    def __init__(self, path: Path, extra: tuple[tuple[str, str, str], ...] = ()):
        """`extra`: more channels (column, slot, unit), e.g. the per-wheel ones of a 4x4 bench."""
        self.path = path
        self._f: io.TextIOWrapper | None = open(path, "w", encoding="utf-8", newline="\n")
        self._f.write(",".join(col for col, _, _ in RECORDED + extra) + "\n")
        plain = [(attr, unit) for _, attr, unit in extra if "." not in attr]
        self._extra = _tuple_of([attr for attr, _ in plain])
        self._extra_k = [3.6 if unit == "km/h" else 1.0 for _, unit in plain]
        # the energy ledgers' components: "ledger slot.component", cumulative J written in kJ
        ledgers = [attr for _, attr, _ in extra if "." in attr]
        self._ledgers = _tuple_of(ledgers)
        # the whole row in one call (record/decimals.py: compiled, Python's digits written in C)
        self._row = row_formatter(_PLACES + (5,) * len(plain) + (3,) * len(ledgers))
        self.rows = 0
        self._flushed_t = 0.0

    def write(self, sig: Signals) -> None:
        # one row in the column order of RECORDED (tests hold the two together)
        f = self._f
        if f is None:
            return
        t = sig.t_s
        f.write(self._row((t, sig.speed_mps * 3.6, sig.set_speed_mps * 3.6, sig.force_N, sig.load_cell_N,
                              sig.accel_mps2, sig.gear, sig.target_speed_mps * 3.6, sig.pedal * 100, sig.brake * 100,
                              sig.clutch * 100, sig.engine_rpm)
                             + tuple([v * k for v, k in zip(self._extra(sig), self._extra_k)])
                             + tuple([v / 1000.0 + 0.0 for v in self._ledgers(sig)])))
        self.rows += 1
        if t - self._flushed_t >= FLUSH_EVERY_S:
            f.flush()
            self._flushed_t = t

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None


def read_recording(path: Path):
    """-> (column names, rows x columns float array) of a recording.csv; a line cut short by a
    killed run is left out."""
    import numpy as np

    with path.open(encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([r for r in rows[1:] if len(r) == len(header)], dtype=float).reshape(-1, len(header))
    return header, data
