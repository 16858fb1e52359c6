"""The simulated car standing on the rollers: what it resists with, what it drives with, and what
turns with it. Pure physics, no clock and no bench (docs/physics.md, CAR-1..CAR-4). The virtual
bench and the tests use it; a real bench has the real car instead.

Its actuator inputs (pedal, brake, clutch, gear) are written by the driver robot's actuators.
"""

from __future__ import annotations

from maneuver.params.vehicle import Vehicle
from maneuver.sim import powertrain as ptm

# Below this speed the car's constant loss fades linearly to zero, so a car at rest feels no force,
# and a brake holds the car statically: it takes up the drive force up to its own (CAR-3).
STANDSTILL_MPS = 0.1


class CarOnRollers:
    __slots__ = ("vehicle", "gear", "mass_on_rollers_kg", "c0", "c1", "c2", "pt", "brake",
                 "brake_force_max_N", "brake_force_N", "_electric")

    def __init__(self, vehicle: Vehicle, loss_scale: float = 1.0):
        self.vehicle = vehicle
        r = vehicle.wheels.radius_m
        self.mass_on_rollers_kg = vehicle.neutral_inertia_on_rollers_kg
        self.c0, self.c1, self.c2 = vehicle.on_rollers.coefficients().scaled(loss_scale).si()
        self.pt = ptm.build(vehicle.powertrain, r) if vehicle.powertrain else None
        self._electric = self.pt is not None and self.pt.kind == "electric"
        b = vehicle.brakes
        # CAR-3: on a single-axle bench only the driven axle's brakes act on the roller
        self.brake_force_max_N = b.max_force_N * b.driven_axle_share if b else 0.0
        self.brake = 0.0
        self.brake_force_N = 0.0
        self.gear = 0

    def set_gear(self, gear: int) -> None:
        """Neutral (0) or a gear; for an automatic, 0 is N and anything else is D."""
        self.gear = gear
        if self.pt is not None:
            self.pt.gear = gear

    @property
    def engine_rpm(self) -> float:
        return self.pt.engine_rpm if self.pt is not None else 0.0

    def loss_N(self, v_mps: float) -> float:
        """CAR-1: the car's own losses on the rollers."""
        if v_mps <= 0.0:
            return 0.0
        c0 = self.c0 if v_mps >= STANDSTILL_MPS else self.c0 * v_mps / STANDSTILL_MPS
        return c0 + (self.c1 + self.c2 * v_mps) * v_mps

    def drive(self, v: float, a_prev: float, dt: float) -> tuple[float, float]:
        """-> (drive minus brake force at the tyre N, inertia coupled to the wheels kg). CAR-2..4."""
        if self.pt is not None:
            f, m = self.pt.drive(v, a_prev, dt)
        else:
            f, m = 0.0, 0.0
        b = self.brake
        if b > 0.0 and (v > 0.0 or f > 0.0):
            fb = b * self.brake_force_max_N
            if v < STANDSTILL_MPS:  # at a standstill the brake holds: static, up to its force
                fb = min(fb, max(0.0, f))
            if self._electric:  # CAR-4: regeneration takes what it can of the driven axle's share
                regen = min(fb, self.pt.regen_available_N(v))
                self.pt.regen_force_N = regen
            self.brake_force_N = fb
            f -= fb
        else:
            self.brake_force_N = 0.0
            if self._electric:
                self.pt.regen_force_N = 0.0
        return f, m
