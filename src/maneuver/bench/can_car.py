"""The car on a CAN bench as the driver robot reaches it: a mirror of its actuators and state.

The robot writes pedal, brake, clutch and gear here as it does on the virtual car; the CAN bench
sends them in ROBOT_CMD every control step and writes back what VEHICLE_MEAS reports (engine speed,
the automatic's gear, lock-up, shift time left). The powertrain object holds the data-sheet values
the robot's feed-forward reads (ratios, engine map, converter); it is never stepped here: the car's
physics is on the other side of the bus.
"""

from __future__ import annotations

from maneuver.params.vehicle import Vehicle
from maneuver.sim import powertrain as ptm
from maneuver.sim.car import brake_force_on_rollers_N


class RemoteCar:
    def __init__(self, vehicle: Vehicle, all_wheels: bool = False):
        """`all_wheels`: every wheel stands on a roller (4x4, 4x2), so every brake acts on one."""
        self.vehicle = vehicle
        self.pt = ptm.build(vehicle.powertrain, vehicle.wheels.radius_m)
        self.brake_force_max_N = brake_force_on_rollers_N(vehicle, all_wheels)
        self.brake = 0.0
        self.extra_brake = [0.0, 0.0, 0.0, 0.0]  # `set brake`: sent in BRAKE_HOLD when it changes
        self.gear = 0
        self.mass_on_rollers_kg = vehicle.neutral_inertia_on_rollers_kg

    def set_gear(self, gear: int) -> None:
        self.gear = gear
        self.pt.gear = gear

    @property
    def engine_rpm(self) -> float:
        return self.pt.engine_rpm

    def update(self, v: tuple) -> None:
        """The car's state from a VEHICLE_MEAS frame's values (can_protocol.VEHICLE_SIGNALS)."""
        engine_w, selected, locked, shift_left_s, _alive, manual_gear = v
        pt = self.pt
        pt.engine_w = float(engine_w)
        pt.locked = bool(locked)
        if hasattr(pt, "selected"):
            pt.selected = int(selected)
            pt.shift_left_s = float(shift_left_s)
            pt.manual_gear = int(manual_gear) or None
