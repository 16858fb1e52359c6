"""The signals a sequence can name in conditions, checks and monitors.

One table, shared by the checker (which validates names and dimensions before anything moves)
and the runner (which reads the values). Each signal is a slot of ``maneuver.scheduler.signals.
Signals``; ``attr`` names that slot.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class SignalInfo:
    name: str
    attr: str
    dimension: str
    description: str


SIGNALS: dict[str, SignalInfo] = {
    s.name: s
    for s in [
        SignalInfo("speed", "speed_mps", "speed", "roller surface speed from the encoder"),
        SignalInfo("set_speed", "set_speed_mps", "speed", "roller speed set point sent to the bench"),
        SignalInfo("force", "force_N", "force", "tyre force derived from the load cell"),
        SignalInfo("load_cell", "load_cell_N", "force", "raw load-cell reading (machine braking force)"),
        SignalInfo("accel", "accel_mps2", "acceleration", "acceleration of the simulated road vehicle"),
        SignalInfo("gear", "gear", "count", "selected gear, 0 = neutral"),
        SignalInfo("time", "step_time_s", "time", "time since the current statement started"),
        SignalInfo("distance", "distance_m", "length", "distance driven since the run started"),
    ]
}

#: the slots recorded to the measurement file, in column order, with their units
RECORDED: tuple[tuple[str, str, str], ...] = (
    ("time_s", "t_s", "s"),
    ("speed_kmh", "speed_mps", "km/h"),
    ("set_speed_kmh", "set_speed_mps", "km/h"),
    ("force_N", "force_N", "N"),
    ("load_cell_N", "load_cell_N", "N"),
    ("accel_mps2", "accel_mps2", "m/s^2"),
    ("gear", "gear", ""),
)
