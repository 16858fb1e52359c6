"""Charts in report.html: described here as data, drawn in the page by uPlot (vendored in assets/,
see assets/SOURCES.md) through assets/charts.js. The page stays one file: the library, its style,
the glue and every chart's (decimated) data are inside it."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from maneuver.report.html.markup import _e

ASSETS = Path(__file__).resolve().parent / "assets"

# colours: measured orange, target blue, windows and tolerances purple/red, so every chart reads alike
MEASURED = "#e6550d"
TARGET = "#3182bd"
WINDOW = "#7b3294"
LIMIT = "#b00020"
GREY = "#777777"
PALETTE = ("#e6550d", "#31a354", "#756bb1", "#636363", "#d6616b", "#3182bd", "#8c6d31", "#e7969c", "#17becf",
           "#bcbd22")


@dataclass
class Chart:
    """One chart: an x axis shared by every series (None where a series has no value)."""

    title: str
    x_label: str
    y_label: str
    x: list
    note: str = ""  # what the chart shows, under its title (HTML)
    height: int = 280
    group: str | None = None  # charts of a group zoom together
    y2_label: str | None = None
    y_include: tuple[float, float] | None = None  # the y range holds these values, whatever the data
    series: list[dict] = field(default_factory=list)
    data: list[list] = field(default_factory=list)
    bands: list[list] = field(default_factory=list)
    marks: list[dict] = field(default_factory=list)
    keys: list[str] = field(default_factory=list)  # the marks' legend (HTML)

    def add(self, label: str, y: list, color: str, kind: str = "line", width: float = 1.5, dash: bool = False,
            scale: str = "y", span_gaps: bool = False, size: int = 0) -> int:
        """A series; -> its index in the chart's data (x is 0)."""
        s = {"label": label, "color": color, "kind": kind, "width": width, "scale": scale}
        if dash:
            s["dash"] = [6, 4]
        if span_gaps:
            s["spanGaps"] = True
        if size:
            s["size"] = size
        self.series.append(s)
        self.data.append(y)
        return len(self.data)

    def band(self, upper: int, lower: int, fill: str) -> None:
        """Shade between two series (indices from add)."""
        self.bands.append([upper, lower, fill])

    def mark(self, kind: str, color: str, **where) -> None:
        """xspan (x0, x1), yspan (y0, y1), vline (x), hline (y), hseg (x0, x1, y), ring (x, y); optional
        label, alpha, dash, scale."""
        self.marks.append({"kind": kind, "color": color, **where})

    def key(self, color: str, text: str, shape: str = "span") -> None:
        self.keys.append(f'<span class="swatch {shape}" style="--c:{color}"></span>{text}')

    def spec(self, chart_id: str) -> dict:
        out = {"id": chart_id, "height": self.height, "x": {"label": self.x_label}, "y": {"label": self.y_label},
               "data": [self.x] + self.data, "series": self.series, "bands": self.bands, "marks": self.marks}
        if self.group:
            out["group"] = self.group
        if self.y2_label:
            out["y2"] = {"label": self.y2_label}
        if self.y_include:
            out["y"]["include"] = list(self.y_include)
        return out


class Charts:
    """The page's charts: each `place` returns the chart's HTML; `scripts` what draws them."""

    def __init__(self):
        self.specs: list[dict] = []

    def place(self, chart: Chart) -> str:
        chart_id = f"chart-{len(self.specs) + 1}"
        self.specs.append(chart.spec(chart_id))
        keys = "".join(f"<span class='mark'>{k}</span>" for k in chart.keys)
        return (f"<figure class='chart-box'><figcaption><b>{_e(chart.title)}</b>"
                f"{' &mdash; ' + chart.note if chart.note else ''}</figcaption>"
                f"<div class='chart' id='{chart_id}' style='min-height:{chart.height + 40}px'></div>"
                + (f"<div class='marks'>{keys}</div>" if keys else "") + "</figure>")

    def group(self, *charts: Chart) -> str:
        """Charts that zoom together (a measurement over its residual)."""
        key = f"group-{len(self.specs) + 1}"
        for c in charts:
            c.group = key
        return "".join(self.place(c) for c in charts)

    def styles(self) -> str:
        return (ASSETS / "uPlot.min.css").read_text(encoding="utf-8") if self.specs else ""

    def scripts(self) -> str:
        if not self.specs:
            return ""
        # "<" as \u003c: no text of the run (a sequence's name, a trace file's) can end the script element
        data = json.dumps(self.specs, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
        lib = (ASSETS / "uPlot.iife.min.js").read_text(encoding="utf-8")
        glue = (ASSETS / "charts.js").read_text(encoding="utf-8")
        return ("<script type='application/json' id='maneuver-chart-data'>" + data + "</script>\n"
                "<!-- uPlot 1.6.32, https://github.com/leeoniya/uPlot, MIT licence, Copyright (c) 2022 Leon Sorokin -->\n"
                f"<script>{lib}</script>\n<script>{glue}</script>")
