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
        SignalInfo("accel", "accel_mps2", "acceleration", "set-point acceleration: the road model's, or the motoring ramp's"),
        SignalInfo("gear", "gear", "count", "selected gear, 0 = neutral"),
        SignalInfo("time", "step_time_s", "time", "time since the current statement started"),
        SignalInfo("distance", "distance_m", "length", "distance driven since the run started"),
        SignalInfo("target_speed", "target_speed_mps", "speed", "the driver robot's speed reference"),
        SignalInfo("pedal", "pedal", "ratio", "accelerator pedal position (robot actuator)"),
        SignalInfo("brake", "brake", "ratio", "brake pedal position (robot actuator)"),
        SignalInfo("clutch", "clutch", "ratio", "clutch engagement, 100 % = engaged"),
        SignalInfo("engine_speed", "engine_rpm", "rotational_speed", "engine (or motor) speed"),
    ]
}


@dataclass(frozen=True, slots=True)
class MetricInfo:
    name: str
    dimension: str
    source: str  # "trace" (a drive cycle in the step) | "shift" (the step's shift manoeuvres)
    description: str


#: figures a step computes, checkable with the same comparison forms as signals
METRICS: dict[str, MetricInfo] = {
    x.name: x
    for x in [
        MetricInfo("rmsse", "speed", "trace", "SAE J2951 root-mean-square speed error"),
        MetricInfo("er", "ratio", "trace", "SAE J2951 energy rating"),
        MetricInfo("dr", "ratio", "trace", "SAE J2951 distance rating"),
        MetricInfo("eer", "ratio", "trace", "SAE J2951 energy economy rating"),
        MetricInfo("ascr", "ratio", "trace", "SAE J2951 absolute speed change rating"),
        MetricInfo("iwr", "ratio", "trace", "SAE J2951 inertial work rating"),
        MetricInfo("violations", "count", "trace", "speed-window violations of the EPA window"),
        MetricInfo("shift_time", "time", "shift", "from the shift request to the clutch locked"),
        MetricInfo("peak_jerk", "jerk", "shift", "largest |da/dt| from the request to 0.5 s after the shift"),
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
    ("target_speed_kmh", "target_speed_mps", "km/h"),
    ("pedal_pct", "pedal", "%"),
    ("brake_pct", "brake", "%"),
    ("clutch_pct", "clutch", "%"),
    ("engine_rpm", "engine_rpm", "rpm"),
)
