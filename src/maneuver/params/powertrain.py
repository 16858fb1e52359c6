"""Powertrain, brake and driver-robot tables of a vehicle file (docs/vehicles.md, docs/driver.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator
from maneuver.params.strict import Strict


class Engine(Strict):
    idle_rpm: float = Field(ge=300.0, le=2000.0)
    max_rpm: float = Field(ge=2000.0, le=12000.0)
    inertia_kg_m2: float = Field(gt=0.0, le=5.0, description="crankshaft, flywheel and clutch plate I_e")
    full_load_rpm: list[float] = Field(min_length=2, description="speeds of the full-load curve")
    full_load_Nm: list[float] = Field(min_length=2, description="full-load torque at those speeds")
    drag_Nm: list[float] = Field(min_length=2, description="drag torque at closed throttle, same speeds")

    @model_validator(mode="after")
    def _curves(self) -> "Engine":
        n = len(self.full_load_rpm)
        if len(self.full_load_Nm) != n or len(self.drag_Nm) != n:
            raise ValueError("full_load_rpm, full_load_Nm and drag_Nm need the same number of points")
        if any(b <= a for a, b in zip(self.full_load_rpm, self.full_load_rpm[1:])):
            raise ValueError("full_load_rpm must increase")
        if any(not 0.0 <= t <= 2000.0 for t in self.full_load_Nm) or any(not 0.0 <= t <= 500.0 for t in self.drag_Nm):
            raise ValueError("torques must lie in 0..2000 Nm (full load) and 0..500 Nm (drag)")
        if self.idle_rpm >= self.max_rpm:
            raise ValueError("idle_rpm must be below max_rpm")
        return self


class ShiftSchedule(Strict):
    """Vehicle speeds of the up- and downshift lines, per gear change, at light and at full pedal."""

    upshift_kmh: list[float] = Field(min_length=1, description="1->2, 2->3, ... at light pedal")
    upshift_full_pedal_kmh: list[float] | None = None
    downshift_kmh: list[float] = Field(min_length=1, description="2->1, 3->2, ... at light pedal")
    downshift_full_pedal_kmh: list[float] | None = None

    @model_validator(mode="after")
    def _hysteresis(self) -> "ShiftSchedule":
        if len(self.downshift_kmh) != len(self.upshift_kmh):
            raise ValueError("upshift_kmh and downshift_kmh need one entry per gear change")
        for full in (self.upshift_full_pedal_kmh, self.downshift_full_pedal_kmh):
            if full is not None and len(full) != len(self.upshift_kmh):
                raise ValueError("the full-pedal lines need one entry per gear change")
        if any(d >= u for d, u in zip(self.downshift_kmh, self.upshift_kmh)):
            raise ValueError("each downshift speed must lie below its upshift speed (hysteresis)")
        return self


class TorqueConverter(Strict):
    capacity_Nm_per_rad2_s2: float = Field(gt=0.0, le=0.1, description="K_c of T_p = K_c w_e (w_e - w_t)")
    stall_torque_ratio: float = Field(default=2.0, ge=1.0, le=4.0)
    coupling_speed_ratio: float = Field(default=0.85, gt=0.3, lt=1.0)
    lockup_kmh: float = Field(default=60.0, ge=0.0, le=250.0)
    lockup_min_gear: int = Field(default=3, ge=1, le=12)


class Powertrain(Strict):
    type: Literal["manual", "automatic", "electric"]
    final_drive: float = Field(gt=0.5, le=20.0)
    efficiency: float = Field(default=0.9, gt=0.5, le=1.0, description="drive-line efficiency eta_tf")
    ratios: list[float] = Field(default=[1.0], min_length=1, max_length=12, description="gear ratios, 1st first")
    gearbox_inertia_kg_m2: float = Field(default=0.01, ge=0.0, le=2.0, description="I_t at the gearbox input")
    clutch_capacity_Nm: float = Field(default=250.0, gt=0.0, le=5000.0)
    shift_time_s: float = Field(default=0.35, gt=0.0, le=3.0, description="automatic: ratio change duration")
    engine: Engine | None = None
    shift_schedule: ShiftSchedule | None = None
    torque_converter: TorqueConverter | None = None
    # electric drive
    motor_torque_Nm: float | None = Field(default=None, gt=0.0, le=5000.0)
    motor_power_kW: float | None = Field(default=None, gt=0.0, le=1000.0)
    motor_max_rpm: float | None = Field(default=None, gt=1000.0, le=30000.0)
    motor_inertia_kg_m2: float = Field(default=0.05, ge=0.0, le=2.0)
    regen_torque_Nm: float = Field(default=0.0, ge=0.0, le=5000.0)
    regen_power_kW: float = Field(default=0.0, ge=0.0, le=1000.0)

    @model_validator(mode="after")
    def _complete(self) -> "Powertrain":
        if any(r <= 0.0 or r > 20.0 for r in self.ratios):
            raise ValueError("every gear ratio must lie in (0, 20]")
        if self.type in ("manual", "automatic"):
            if self.engine is None:
                raise ValueError(f"a {self.type} powertrain needs an [powertrain.engine] table")
            if self.shift_schedule is None:
                raise ValueError(f"a {self.type} powertrain needs a [powertrain.shift_schedule] table")
            if len(self.shift_schedule.upshift_kmh) != len(self.ratios) - 1:
                raise ValueError("the shift schedule needs one entry per gear change (len(ratios) - 1)")
        if self.type == "automatic" and self.torque_converter is None:
            raise ValueError("an automatic powertrain needs a [powertrain.torque_converter] table")
        if self.type == "electric":
            if self.motor_torque_Nm is None or self.motor_power_kW is None or self.motor_max_rpm is None:
                raise ValueError("an electric powertrain needs motor_torque_Nm, motor_power_kW and motor_max_rpm")
            if len(self.ratios) != 1:
                raise ValueError("an electric powertrain has a single ratio (ratios = [1.0] and final_drive)")
        return self

    @property
    def gears(self) -> int:
        return 0 if self.type == "electric" else len(self.ratios)


class Brakes(Strict):
    max_force_N: float = Field(gt=0.0, le=100000.0, description="total tyre braking force at full pedal")
    driven_axle_share: float = Field(default=0.7, gt=0.0, le=1.0,
                                     description="share of the braking on the driven axle (the one on the roller)")


class Driver(Strict):
    """Tuning of the driver robot; the defaults work for every shipped vehicle (docs/driver.md)."""

    preview_s: float = Field(default=0.4, ge=0.0, le=5.0, description="look-ahead on the trace")
    kp_per_s: float = Field(default=1.6, ge=0.0, le=50.0, description="speed-error gain, (m/s^2)/(m/s)")
    ki_per_s2: float = Field(default=0.4, ge=0.0, le=50.0)
    pedal_rate_per_s: float = Field(default=4.0, gt=0.0, le=100.0, description="actuator rate limit, full travel/s")
    brake_rate_per_s: float = Field(default=4.0, gt=0.0, le=100.0)
    clutch_rate_per_s: float = Field(default=5.0, gt=0.0, le=100.0)
    actuator_delay_s: float = Field(default=0.05, ge=0.0, le=1.0)
    gear_lever_time_s: float = Field(default=0.25, ge=0.0, le=3.0, description="lever travel between gears")
    launch_time_s: float = Field(default=1.0, gt=0.0, le=10.0, description="clutch engagement when moving off")
    decelerate_with: Literal["brakes", "dyno"] = "brakes"
    control_period_s: float = Field(default=0.01, ge=0.001, le=0.1,
                                    description="the robot's controller runs at this period (100 Hz)")
