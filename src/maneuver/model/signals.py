"""The signals a sequence can name in conditions, checks and monitors.

One table, shared by the checker (which validates names and dimensions before anything moves)
and the runner (which reads the values). Each signal is a slot of ``maneuver.record.signals.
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


WHEEL_NAMES = ("front_left", "front_right", "rear_left", "rear_right")
_SHORT = ("fl", "fr", "rl", "rr")
PER_WHEEL = {  # family -> (slot prefix, dimension, description)
    "roller_speed": ("roller_speed", "speed", "surface speed of the roller under this wheel (encoder)"),
    "wheel_speed": ("wheel_speed", "speed", "surface speed of this virtual wheel"),
    "slip": ("slip", "count", "slip of this wheel on the virtual road, (w r - v) / v"),
    "tyre_force": ("tyre_force", "force", "longitudinal tyre force on the virtual road"),
    "normal_load": ("normal_load", "force", "normal load of this wheel"),
}
for _fam, (_prefix, _dim, _desc) in PER_WHEEL.items():
    for _w, _s in zip(WHEEL_NAMES, _SHORT):
        SIGNALS[f"{_fam}.{_w}"] = SignalInfo(f"{_fam}.{_w}", f"{_prefix}_{_s}", _dim, _desc)
PER_WHEEL_SLOTS = tuple(f"{p}_{s}" for p, _, _ in PER_WHEEL.values() for s in _SHORT)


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


#: the per-wheel channels a 4x4 or 4x2 bench records besides RECORDED
RECORDED_PER_WHEEL: tuple[tuple[str, str, str], ...] = tuple(
    (f"{fam}_{w}_{'kmh' if dim == 'speed' else ('N' if dim == 'force' else '1')}", f"{prefix}_{s}",
     "km/h" if dim == "speed" else ("N" if dim == "force" else ""))
    for fam, (prefix, dim, _) in PER_WHEEL.items() for w, s in zip(WHEEL_NAMES, _SHORT))


#: the energy ledgers' components (sim/energy.py, docs/physics.md EN-1..EN-4): the plant's on a
#: virtual bench, and the simulated road's
ENERGY_PLANT = ("tractive", "rollers", "robot_brake", "car_on_rollers", "bench_parasitic", "kinetic")
ENERGY_ROAD = ("tyre", "aerodynamic", "rolling", "grade", "bench_brake", "inertial")

#: the energy channels, cumulative since the run's start in kJ ("ledger.component" read from the
#: signals' ledger slots); the plant's only where the bench's physics is modelled
RECORDED_ENERGY_PLANT: tuple[tuple[str, str, str], ...] = tuple(
    (f"energy_{k}_kJ", f"plant_energy.{k}", "kJ") for k in ENERGY_PLANT)
RECORDED_ENERGY_ROAD: tuple[tuple[str, str, str], ...] = tuple(
    (f"energy_{k}_kJ", f"road_energy.{k}", "kJ") for k in ENERGY_ROAD)

#: the unit of every recorded column (recording.csv, recording.mf4, plots)
COLUMN_UNITS: dict[str, str] = {col: unit for col, _, unit in RECORDED + RECORDED_PER_WHEEL + RECORDED_ENERGY_PLANT
                                + RECORDED_ENERGY_ROAD}


#: what a `repeat until` judges: figures of the step's coastdowns so far (attributes of
#: scheduler/figures.py's Figures, in the same form as the live signals)
FIGURES: dict[str, SignalInfo] = {
    f.name: f
    for f in [
        SignalInfo("precision", "precision", "ratio",
                   "worst band's statistical precision over the step's coastdowns (70/220/EEC; from 4 runs)"),
        SignalInfo("force_error", "force_error_N", "force",
                   "largest |measured - target| band force of the last coastdown (GTR 15's 10 N criterion)"),
        SignalInfo("band_error", "band_error", "ratio", "largest |band time error| of the last coastdown"),
        SignalInfo("coastdowns", "coastdowns", "count", "coastdowns completed in the step so far"),
    ]
}
