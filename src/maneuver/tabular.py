"""The CSV tables a user writes (drive traces, road profiles): their rows, within the limits, and
every problem of the CSV itself as a located error (a quoted field over csv's field limit, a stray
quote, a NUL) instead of csv's own exception.
"""

from __future__ import annotations

import csv
import math

from maneuver.errors import ConfigFileError, Span
from maneuver.limits import MAX_TABLE_BYTES, oversize


def rows(text: str, path: str) -> list[tuple[int, list[str]]]:
    """(line, cells) of every row; lines counted at '\\n' only, as errors show them."""
    too_big = oversize(text, MAX_TABLE_BYTES)
    if too_big is not None:  # refused before anything reads it (and the line is not echoed)
        line, col, length, message = too_big
        raise ConfigFileError(path, Span(line, col, length), message, source="")
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    reader = csv.reader(lines)
    out = []
    try:
        for row in reader:
            out.append((reader.line_num, row))
    except csv.Error as e:
        raise ConfigFileError(path, Span(max(1, reader.line_num), 1, 1), f"not valid CSV: {e}",
                              "one row a line, cells separated by ',', numbers unquoted", source=text) from None
    return out


def finite(values: list[float]) -> bool:
    """Every number of a row is finite: 'inf' and 'nan' read as floats, but no time, distance,
    speed or grade is either."""
    return all(math.isfinite(x) for x in values)
