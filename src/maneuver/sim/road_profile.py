"""A road profile from a file: along the distance driven, the grade, the bend and the surface.

CSV with a header: ``distance_m`` and any of ``grade_pct``, ``bend_radius_m`` (positive: a left bend,
negative: a right bend, 0: straight) and ``surface`` (a name from sim/tyre.py, for all four wheels).
Each row holds from its distance to the next row's (piecewise constant), the last to the end.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

from maneuver import tabular
from maneuver.errors import ConfigFileError, Span, read_user_file
from maneuver.limits import MAX_TABLE_BYTES
from maneuver.sim.tyre import SURFACES

COLUMNS = ("distance_m", "grade_pct", "bend_radius_m", "surface")


@dataclass(frozen=True)
class RoadProfile:
    path: str
    distance_m: tuple[float, ...]
    grade: tuple[float, ...] | None
    bend_radius_m: tuple[float, ...] | None
    surface: tuple[str, ...] | None

    def index_at(self, d: float) -> int:
        return max(0, bisect_right(self.distance_m, d) - 1)


def load(path: str | Path) -> RoadProfile:
    p = Path(path)
    text = read_user_file(p, "road profile", MAX_TABLE_BYTES)
    rows = tabular.rows(text, str(p))
    col = _columns([r for _, r in rows[:1]], str(p), text)
    d, g, b, s = [], [], [], []
    for ln, row in rows[1:]:
        if not "".join(row).strip():
            continue
        try:
            d.append(float(row[col["distance_m"]]))
            if "grade_pct" in col:
                g.append(float(row[col["grade_pct"]]) / 100.0)
            if "bend_radius_m" in col:
                b.append(float(row[col["bend_radius_m"]]))
            if "surface" in col:
                s.append(row[col["surface"]].strip())
        except (ValueError, IndexError):
            raise ConfigFileError(str(p), Span(ln, 1, max(1, len(",".join(row)))), "not a number in this row",
                                  source=text) from None
        problem = _row_problem(d, g, b, s)
        if problem is not None:
            raise ConfigFileError(str(p), Span(ln, 1, 1), *problem, source=text)
    if not d:
        raise ConfigFileError(str(p), Span(1, 1, 1), "the road profile has no rows", source=text)
    return RoadProfile(str(p), tuple(d), tuple(g) if g else None, tuple(b) if b else None, tuple(s) if s else None)


def _columns(rows: list[list[str]], path: str, text: str) -> dict[str, int]:
    """The header's columns by name: distance_m and at least one other known one."""
    header = [h.strip() for h in rows[0]] if rows else []
    if "distance_m" not in header or not set(header) & set(COLUMNS[1:]):
        # not a road profile: described, its lines never printed (it may be any file at all)
        raise ConfigFileError(path, Span(1, 1, 1), "a road profile needs a header with distance_m and any of "
                              "grade_pct, bend_radius_m, surface", source="")
    unknown = [h for h in header if h not in COLUMNS]
    if unknown:
        raise ConfigFileError(path, Span(1, 1, 1), f"unknown column '{unknown[0]}'",
                              "columns: " + ", ".join(COLUMNS), source=text)
    return {h: i for i, h in enumerate(header)}


def _row_problem(d: list, g: list, b: list, s: list) -> tuple[str, ...] | None:
    """What is wrong with the last row read, as (message[, hint]), or None."""
    if not tabular.finite([x[-1] for x in (d, g, b) if x]):
        return ("not a finite number in this row", "inf and nan are no distance, grade or radius")
    if len(d) > 1 and d[-1] <= d[-2]:
        return ("distance must increase from row to row",)
    if g and not -0.3 <= g[-1] <= 0.3:
        return ("a grade lies within -30 % .. 30 %",)
    if b and b[-1] != 0.0 and abs(b[-1]) < 5.0:
        return ("a bend radius is 0 (straight) or at least 5 m",)
    if s and s[-1] not in SURFACES:
        return (f"unknown road surface '{s[-1]}'", "surfaces: " + ", ".join(SURFACES))
    return None
