"""Recorded channels, written as the run goes (memory does not grow with run length).

CSV with a header of channel names carrying their units. Rows are formatted with a fixed number of
decimals per channel, so the same run gives the same bytes.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from maneuver.model.signals import RECORDED
from maneuver.record.signals import Signals

FLUSH_EVERY_S = 1.0  # at most a second of samples is ever unwritten (a run killed with SIGKILL)


class CsvRecorder:
    def __init__(self, path: Path, extra: tuple[tuple[str, str, str], ...] = ()):
        """`extra`: more channels (column, slot, unit), e.g. the per-wheel ones of a 4x4 bench."""
        self.path = path
        self._f: io.TextIOWrapper | None = open(path, "w", encoding="utf-8", newline="\n")
        self._f.write(",".join(col for col, _, _ in RECORDED + extra) + "\n")
        self._extra = [(attr, 3.6 if unit == "km/h" else 1.0) for _, attr, unit in extra if "." not in attr]
        # the energy ledgers' components: "ledger slot.component", cumulative J written in kJ
        self._ledgers = [tuple(attr.split(".")) for _, attr, _ in extra if "." in attr]
        self.rows = 0
        self._flushed_t = 0.0

    def write(self, sig: Signals) -> None:
        # one row in the column order of RECORDED (tests hold the two together)
        f = self._f
        if f is None:
            return
        t = sig.t_s
        f.write(f"{t:.3f},{sig.speed_mps * 3.6:.5f},{sig.set_speed_mps * 3.6:.5f},{sig.force_N:.3f},"
                f"{sig.load_cell_N:.3f},{sig.accel_mps2:.6f},{sig.gear},{sig.target_speed_mps * 3.6:.5f},"
                f"{sig.pedal * 100:.3f},{sig.brake * 100:.3f},{sig.clutch * 100:.3f},{sig.engine_rpm:.1f}")
        for attr, k in self._extra:
            f.write(f",{getattr(sig, attr) * k:.5f}")
        for slot, part in self._ledgers:
            f.write(f",{getattr(getattr(sig, slot), part) / 1000.0 + 0.0:.3f}")
        f.write("\n")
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
