"""Plain-text tables for `maneuver history` (never wrapped to a terminal's width: every line is as long
as its content, so logs and pipes keep it whole) and the PNG of a trend.
"""

from __future__ import annotations

from pathlib import Path


def fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def table(headers: list[str], rows: list[list], right: tuple[int, ...] = ()) -> str:
    """Columns as wide as their widest cell, two spaces apart; `right`: columns aligned right (numbers)."""
    # a cell of several lines (an error's source line and caret) goes on one line: the table stays a table
    cells = [[" / ".join(x.strip() for x in fmt(c).splitlines() if x.strip()) for c in r] for r in [headers, *rows]]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = []
    for r in cells:
        parts = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))]
        lines.append("  ".join(parts).rstrip())
    return "\n".join(lines) + "\n"


def change(old, new) -> tuple[str, str]:
    """A figure's change, absolute and relative to the old value."""
    if isinstance(old, (int, float)) and isinstance(new, (int, float)) and not isinstance(old, bool):
        rel = f"{(new - old) / abs(old) * 100:+.3g} %" if old else "-"
        return f"{new - old:+.6g}", rel
    return "-", "-"


def trend_png(trend, path: Path) -> Path:
    """One line per figure against the recorded runs' times, a panel per unit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    numeric = [n for n in trend.figures
               if any(isinstance(p["values"][n], (int, float)) for p in trend.points)]
    units = list(dict.fromkeys(trend.units[n] for n in numeric)) or [""]
    fig, axes = plt.subplots(len(units), 1, figsize=(8, 2.6 + 2.2 * len(units)), squeeze=False, sharex=True)
    x = [p["started"] for p in trend.points]
    for ax, unit in zip(axes[:, 0], units):
        for n in (n for n in numeric if trend.units[n] == unit):
            ys = [p["values"][n] if isinstance(p["values"][n], (int, float)) else float("nan") for p in trend.points]
            ax.plot(x, ys, marker="o", linewidth=1.2, label=n)
        ax.set_ylabel(unit or "value")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0, 0].set_title(f"{trend.run_id}: {len(trend.points)} recorded runs")
    axes[-1, 0].set_xlabel("run started (UTC)")
    fig.autofmt_xdate()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
    return path
