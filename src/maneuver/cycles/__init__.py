"""Drive cycles (speed traces): the shipped regulatory cycles and user CSV traces.

Shipped files are package data with their provenance in SOURCES.md beside them. A user trace is a
CSV with a header: ``time_s,speed_kmh`` or ``time_s,speed_mph``, optionally a ``gear`` column
(the trace's own gear table, 0 = neutral). Times must increase strictly; speeds must be >= 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from maneuver import tabular
from maneuver.errors import ConfigFileError, Span, read_user_file
from maneuver.limits import MAX_TABLE_BYTES
from maneuver.units import KMH, MPH

if TYPE_CHECKING:  # numpy is imported when a trace is read: checking a coastdown reads none
    import numpy as np

#: shipped cycle name (as written in a sequence) -> file
SHIPPED = {"HWFET": "hwfet.csv", "UDDS": "udds.csv", "US06": "us06.csv", "WLTC3b": "wltc3b.csv",
           "WLTC": "wltc3b.csv", "NEDC": "nedc.csv"}

#: named phases, (start s, end s) on the cycle's own time axis
PHASES: dict[str, dict[str, tuple[float, float]]] = {
    # UN GTR 15 Annex 1, class 3b: low 589 s, medium 433 s, high 455 s, extra-high 323 s
    "wltc3b.csv": {"low": (0.0, 589.0), "medium": (589.0, 1022.0), "high": (1022.0, 1477.0),
                   "extra_high": (1477.0, 1800.0)},
    # 40 CFR 86: the cold-transient (bag 1) and stabilised (bag 2) phases of the FTP's UDDS
    "udds.csv": {"transient": (0.0, 505.0), "stabilized": (505.0, 1369.0)},
    # UNECE R83: four urban ECE-15 cycles, then the extra-urban EUDC
    "nedc.csv": {"ece": (0.0, 780.0), "eudc": (780.0, 1180.0)},
}


@dataclass(frozen=True)
class Trace:
    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    gear: np.ndarray | None = None

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        import numpy as np

        return float(np.trapezoid(self.speed_mps, self.time_s))

    @property
    def mean_kmh(self) -> float:
        return self.distance_m / self.duration_s * 3.6

    @property
    def max_kmh(self) -> float:
        return float(self.speed_mps.max() * 3.6)

    def phase(self, start_s: float, end_s: float, name: str) -> "Trace":
        keep = (self.time_s >= start_s - 1e-9) & (self.time_s <= end_s + 1e-9)
        gear = self.gear[keep] if self.gear is not None else None
        return Trace(name, self.time_s[keep] - start_s, self.speed_mps[keep], gear)

    def repeated(self, n: int) -> "Trace":
        import numpy as np

        if n == 1:
            return self
        ts, vs, gs = [self.time_s], [self.speed_mps], [self.gear] if self.gear is not None else None
        for i in range(1, n):
            ts.append(self.time_s[1:] + i * self.duration_s)
            vs.append(self.speed_mps[1:])
            if gs is not None:
                gs.append(self.gear[1:])
        return Trace(f"{self.name} x{n}", np.concatenate(ts), np.concatenate(vs),
                     np.concatenate(gs) if gs is not None else None)


def phases_of(name: str) -> dict[str, tuple[float, float]]:
    return PHASES.get(SHIPPED.get(name, ""), {})


@lru_cache(maxsize=None)
def shipped(name: str) -> Trace:
    fname = SHIPPED[name]
    text = resources.files("maneuver.cycles").joinpath(fname).read_text(encoding="utf-8")
    return parse_csv(text, fname, name)


def load(path: str | Path) -> Trace:
    return parse_csv(read_user_file(path, "trace", MAX_TABLE_BYTES), str(path), Path(path).stem)


def parse_csv(text: str, path: str, name: str) -> Trace:
    rows = tabular.rows(text, path)
    if not rows:
        raise ConfigFileError(path, Span(1, 1, 1), "the trace is empty", source=text)
    header = [h.strip() for h in rows[0][1]]
    if "time_s" not in header or not ({"speed_kmh", "speed_mph"} & set(header)):
        # not a trace: described, its lines never printed (it may be any file at all)
        raise ConfigFileError(path, Span(1, 1, 1), "a trace needs a header with time_s and speed_kmh or speed_mph",
                              "e.g. time_s,speed_kmh", source="")
    it = header.index("time_s")
    unit = "speed_kmh" if "speed_kmh" in header else "speed_mph"
    iv = header.index(unit)
    ig = header.index("gear") if "gear" in header else None
    scale = KMH if unit == "speed_kmh" else MPH
    t, v, g = [], [], []
    for ln, row in rows[1:]:
        if not row or not "".join(row).strip():
            continue
        try:
            t.append(float(row[it]))
            v.append(float(row[iv]) * scale)
            if ig is not None:
                g.append(int(row[ig]))
        except (ValueError, IndexError):
            raise ConfigFileError(path, Span(ln, 1, len(",".join(row))), "not a number in this row",
                                  source=text) from None
        if not tabular.finite([t[-1], v[-1]]):
            raise ConfigFileError(path, Span(ln, 1, max(1, len(",".join(row)))), "not a finite number in this row",
                                  "inf and nan are no time or speed", source=text)
        if v[-1] < 0 or v[-1] != v[-1]:
            raise ConfigFileError(path, Span(ln, 1, 1), "speeds must be zero or positive", source=text)
        if len(t) > 1 and t[-1] <= t[-2]:
            raise ConfigFileError(path, Span(ln, 1, 1), "time must increase from row to row", source=text)
    if len(t) < 2:
        raise ConfigFileError(path, Span(1, 1, 1), "a trace needs at least two rows", source=text)
    import numpy as np

    return Trace(name, np.array(t) - t[0], np.array(v), np.array(g) if ig is not None else None)
