"""`maneuver plot DIR [CHANNEL...]`: PNGs of recorded channels, against run time, with the step
boundaries marked (docs/reports.md). matplotlib draws them (the Agg backend: no screen needed)."""

from __future__ import annotations

import difflib
import json
from pathlib import Path


from maneuver.model.signals import COLUMN_UNITS
from maneuver.report.recording import read_recording

DEFAULT = ("speed_kmh", "set_speed_kmh", "force_N")


class PlotError(ValueError):
    pass


def plot_channels(run_dir: Path, channels: list[str] | None = None, out: Path | None = None) -> Path:
    """One PNG with a panel per unit (channels of the same unit share a panel); -> its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    header, data = read_recording(run_dir / "recording.csv")
    wanted = list(channels) if channels else [c for c in DEFAULT if c in header]
    for c in wanted:
        if c not in header:
            close = difflib.get_close_matches(c, header[1:], n=1)
            raise PlotError(f"no channel '{c}' in {run_dir / 'recording.csv'}"
                            + (f"; did you mean '{close[0]}'?" if close else "; channels: " + ", ".join(header[1:])))
    groups: dict[str, list[str]] = {}
    for c in wanted:  # channels of one unit share a panel
        groups.setdefault(COLUMN_UNITS.get(c, ""), []).append(c)
    events = [json.loads(x) for x in (run_dir / "events.jsonl").read_text(encoding="utf-8").splitlines()] \
        if (run_dir / "events.jsonl").is_file() else []
    starts = [(e["t_s"], e["step"]) for e in events if e["event"] == "step_start"]
    fig, axes = plt.subplots(len(groups), 1, figsize=(11, 2.6 * len(groups) + 0.6), sharex=True, squeeze=False)
    t = data[:, 0]
    for ax, (unit, cols) in zip(axes[:, 0], groups.items()):
        for c in cols:
            ax.plot(t, data[:, header.index(c)], label=c, linewidth=1.0)
        ax.set_ylabel(unit or "-")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        for t0, name in starts:
            ax.axvline(t0, color="0.6", linewidth=0.8, linestyle="--")
    for t0, name in starts:
        axes[0, 0].annotate(name, (t0, 1.0), xycoords=("data", "axes fraction"), fontsize=8, va="bottom")
    axes[-1, 0].set_xlabel("run time, s")
    result = run_dir / "result.json"
    if result.is_file():
        r = json.loads(result.read_text(encoding="utf-8"))
        fig.suptitle(f"{r['sequence'].get('name') or r['sequence']['path']}: {r['verdict']}", fontsize=10)
    out = out or run_dir / ("plot_" + "_".join(wanted) + ".png")
    fig.savefig(out, dpi=100, metadata={"Software": None})  # no version stamp: the same run, the same bytes
    plt.close(fig)
    return out
