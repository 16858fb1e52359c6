"""Bench configuration files (TOML). Shipped benches live in maneuver/benches/ and are named by
file stem (``bench single_roller_2wd``); a sequence may also give a path to a file of its own.

A bench file, like a vehicle file, separates what the bench knows (its calibration, its limits,
its controller) from the hidden truth of the virtual rig (the real parasitic loss), which only the
virtual bench's physics reads.
"""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

from pydantic import Field, field_validator, model_validator

from maneuver.errors import PluginNotFound
from maneuver.params import tomlfile
from maneuver.params.vehicle import RoadLoadCoefficients
from maneuver.params.strict import Strict


class Roller(Strict):
    radius_m: float = Field(gt=0.1, le=2.0, description="roller (drum) radius R")
    inertia_kg_m2: float = Field(gt=0.0, le=10000.0, description="roller and machine rotor inertia I_R")


class Machine(Strict):
    force_limit_N: float = Field(gt=0.0, le=100000.0, description="tangential force limit at the roller")
    speed_limit_kmh: float = Field(gt=0.0, le=400.0)
    motoring_accel_mps2: float = Field(default=1.0, gt=0.0, le=10.0,
                                       description="set-point ramp when the bench motors the car")
    stop_decel_mps2: float = Field(default=2.0, gt=0.0, le=10.0,
                                   description="ramp of the controlled stop")


class SpeedController(Strict):
    kp_N_per_mps: float = Field(gt=0.0, le=1e7)
    ki_N_per_m: float = Field(ge=0.0, le=1e8)


class HighRangeCell(Strict):
    """The second, larger cell of a dual load cell (roller-bench thesis section 3.2.3), with the hand-over band."""

    range_N: float = Field(default=25000.0, gt=0.0, le=200000.0)
    noise_N: float = Field(default=0.0, ge=0.0, le=1000.0)
    resolution_N: float = Field(default=0.0, ge=0.0, le=100.0)
    blend_from_N: float = Field(default=3500.0, gt=0.0, description="below: the small cell alone")
    blend_to_N: float = Field(default=5000.0, gt=0.0, description="above: the large cell alone")


class LoadCell(Strict):
    range_N: float = Field(default=1e6, gt=0.0, le=1e6, description="full scale; a reading saturates there")
    noise_N: float = Field(default=0.0, ge=0.0, le=1000.0, description="standard deviation of the reading")
    resolution_N: float = Field(default=0.0, ge=0.0, le=100.0)
    high: HighRangeCell | None = Field(default=None, description="a second cell in series (dual load cell)")

    @model_validator(mode="after")
    def _hand_over(self) -> "LoadCell":
        h = self.high
        if h is not None:
            if h.blend_to_N <= h.blend_from_N:
                raise ValueError("high.blend_to_N must be above high.blend_from_N")
            if h.blend_to_N > self.range_N:
                raise ValueError(f"the hand-over must end ({h.blend_to_N:g} N) within the small cell's "
                                 f"range ({self.range_N:g} N)")
            if h.range_N <= self.range_N:
                raise ValueError("the high-range cell's range must be above the small cell's")
        return self


class CanLink(Strict):
    """How the CAN bench adapter reaches the dyno (docs/can.md)."""

    interface: str = Field(default="virtual", description="python-can interface: socketcan, pcan, vector, kvaser, "
                                                          "virtual, udp_multicast, ...")
    channel: str = Field(default="maneuver", min_length=1)
    bitrate: int | None = Field(default=None, gt=0, le=8_000_000)
    port: int | None = Field(default=None, ge=1024, le=65535,
                             description="udp_multicast: the UDP port (default python-can's 43113); on Linux every "
                                         "socket on a port hears every group joined on it, so apart runs need apart ports")
    dbc: str = Field(default="dyno.dbc", description="the message database: shipped, or a path next to the bench file")
    watchdog_ms: float = Field(default=50.0, ge=1.0, le=10000.0,
                               description="longest time without a valid frame of a message before the bench is faulted")
    startup_timeout_s: float = Field(default=5.0, gt=0.0, le=600.0, description="how long to wait for the dyno's Ready")
    host_timeout_ms: float = Field(default=100.0, ge=1.0, le=10000.0,
                                   description="the dyno peer's own watchdog on the host's commands")
    emergency_decel_mps2: float = Field(default=6.0, gt=0.0, le=20.0,
                                        description="the dyno peer's ramp on an emergency stop or a silent host")

    @field_validator("interface")
    @classmethod
    def _known_interface(cls, name: str) -> str:
        from can.interfaces import VALID_INTERFACES

        if name not in VALID_INTERFACES:
            close = difflib.get_close_matches(name, sorted(VALID_INTERFACES), n=1)
            raise ValueError(f"unknown python-can interface '{name}'" + (f"; did you mean '{close[0]}'?" if close else
                                                                         "; known: " + ", ".join(sorted(VALID_INTERFACES))))
        return name


class Limit(Strict):
    """Graded reactions to one quantity: the highest threshold it passes decides (docs/can.md)."""

    warn: float | None = Field(default=None, gt=0.0)
    hold: float | None = Field(default=None, gt=0.0)
    stop: float | None = Field(default=None, gt=0.0)
    emergency: float | None = Field(default=None, gt=0.0)

    @model_validator(mode="after")
    def _ordered(self) -> "Limit":
        levels = [x for x in (self.warn, self.hold, self.stop, self.emergency) if x is not None]
        if levels != sorted(levels):
            raise ValueError("the thresholds must rise from warn to hold, stop and emergency")
        return self


class Safety(Strict):
    """The safety layer's limits, outside any sequence: a sequence cannot loosen them."""

    speed_kmh: Limit = Limit()
    force_N: Limit = Limit()
    accel_mps2: Limit = Limit()
    roller_speed_difference_kmh: Limit = Limit()
    hold_s: float = Field(default=5.0, ge=0.0, le=600.0, description="how long 'hold' keeps the speed before stopping")
    emergency_decel_mps2: float = Field(default=6.0, gt=0.0, le=20.0, description="ramp of an emergency stop")
    operator_hold_limit_s: float = Field(default=900.0, gt=0.0, le=86400.0,
                                         description="the longest an operator's hold lasts, then the controlled stop")


class Bench(Strict):
    name: str
    kind: str = Field(default="virtual", description="bench adapter: virtual, virtual_multi, can")
    can: CanLink | None = Field(default=None, description="the CAN link (kind 'can')")
    safety: Safety = Safety()
    layout: str = Field(default="2wd_single_axle")
    roller: Roller
    machine: Machine
    speed_controller: SpeedController
    load_cell: LoadCell = LoadCell()
    encoder_delay_steps: int = Field(default=1, ge=0, le=10)
    parasitic_loss: RoadLoadCoefficients = Field(description="true loss of the virtual rig (hidden)")
    calibration: RoadLoadCoefficients = Field(description="the bench's calibrated loss curve F_p(v)")

    @property
    def roller_mass_kg(self) -> float:
        return self.roller.inertia_kg_m2 / self.roller.radius_m**2


def shipped_benches() -> dict[str, Path]:
    folder = resources.files("maneuver").joinpath("benches")
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir() if str(p).endswith(".toml")}


def resolve_bench(name_or_path: str, base: Path | None = None, folders: tuple[str | Path, ...] = ()) -> Path:
    """A bench by name (the lab's `folders` first, then the shipped ones), or a file path (relative
    to ``base``, the naming file's folder). Whether a sequence may name that file is the checker's
    question (plan/files.py gate)."""
    for folder in folders:
        own = Path(folder) / f"{name_or_path}.toml"
        if "/" not in name_or_path and own.is_file():
            return own
    shipped = shipped_benches()
    if name_or_path in shipped:
        return shipped[name_or_path]
    if name_or_path.endswith(".toml") or "/" in name_or_path:
        p = Path(name_or_path)
        if not p.is_absolute() and base is not None:
            p = base / p
        return p
    known = sorted(set(shipped) | {q.stem for f in folders for q in Path(f).glob("*.toml")})
    raise PluginNotFound(f"unknown bench '{name_or_path}'; {'benches' if folders else 'shipped benches'}: "
                         f"{', '.join(known)}")


def load_bench(path: str | Path) -> Bench:
    return tomlfile.load(path, Bench, "bench")
