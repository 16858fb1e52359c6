"""The recording as an ASAM MDF4 file, through asammdf, for the tools the industry reads it with
(asammdf's GUI, CANape, MDA). docs/reports.md.

Why asammdf: it is the maintained Python implementation of ASAM MDF (reading and writing 4.x,
with events, units and comments); writing the block structure by hand would be a format project
of its own. Every recorded channel becomes a float64 channel with its unit and the signal table's
description, sampled at the recording rate (the gear with a value-to-text conversion: 0 "neutral"); step starts and ends, with their verdicts, and the
run's aborts and monitor trips are MDF events.
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path

from asammdf import MDF, Signal
from asammdf.blocks import v4_constants as v4c
from asammdf.blocks.v4_blocks import EventBlock, FileHistory

from maneuver import __version__

from maneuver.model.signals import COLUMN_UNITS, RECORDED, RECORDED_PER_WHEEL, SIGNALS
from maneuver.report.recording import read_recording

_DESCRIPTIONS = {col: next((s.description for s in SIGNALS.values() if s.attr == attr), "")
                 for col, attr, _ in RECORDED + RECORDED_PER_WHEEL}
# physical values are stored as they are (identity conversion); the gear as a value-to-text table
_CONVERSIONS = {"gear": {**{f"val_{g}": g for g in range(16)},
                         **{f"text_{g}": ("neutral" if g == 0 else f"gear {g}") for g in range(16)}}}
_EVENT_RESOLUTION_S = 1e-3
_START = datetime(2000, 1, 1, tzinfo=timezone.utc)
_EVENTS = ("step_start", "step_end", "abort", "monitor", "safety", "safe_state")


def write_mdf4(recording_csv: Path, events_jsonl: Path, out: Path, title: str = "") -> Path:
    header, table = read_recording(recording_csv)
    t = table[:, 0]
    mdf = MDF(version="4.10")
    # a fixed start time: the same run gives the same bytes (the run's time axis starts at 0 s)
    mdf.header.start_time = _START
    signals = [Signal(table[:, i].copy(), t, name=name, unit=COLUMN_UNITS.get(name, ""),
                      comment=_DESCRIPTIONS.get(name, ""), conversion=_CONVERSIONS.get(name))
               for i, name in enumerate(header) if i > 0]
    if signals:
        mdf.append(signals, comment=f"maneuver recording{': ' + title if title else ''}")
    for line in events_jsonl.read_text(encoding="utf-8").splitlines():
        e = json.loads(line)
        if e["event"] not in _EVENTS:
            continue
        ev = EventBlock(event_type=v4c.EVENT_TYPE_MARKER, sync_type=v4c.EVENT_SYNC_TYPE_S,
                        sync_base=round(e["t_s"] / _EVENT_RESOLUTION_S), sync_factor=_EVENT_RESOLUTION_S,
                        cause=v4c.EVENT_CAUSE_TOOL)
        what = e.get("step") or e.get("reason") or e.get("condition") or e.get("how") or ""
        ev.name = f"{e['event']} {what}".strip()
        ev.comment = json.dumps({k: v for k, v in e.items() if k not in ("event", "t_s")}, sort_keys=True)
        mdf.events.append(ev)
    fh = FileHistory()  # the history entry asammdf would stamp with the time of writing, here fixed
    fh.abs_time = int(_START.timestamp() * 1e9)
    fh.comment = (f"<FHcomment><TX>created from recording.csv</TX><tool_id>maneuver</tool_id>"
                  f"<tool_vendor>maneuver</tool_vendor><tool_version>{__version__}</tool_version></FHcomment>")
    mdf.file_history.append(fh)
    mdf.save(out, overwrite=True, add_history_block=False)
    mdf.close()
    return out
