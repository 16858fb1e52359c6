"""The simulated car standing on the rollers: what it resists with, and what turns with it.

Pure physics, no clock and no bench (docs/physics.md, eqs. CAR-1..CAR-3). The virtual bench and
the tests use it; a real bench has the real car instead.
"""

from __future__ import annotations

from maneuver.params.vehicle import Vehicle

# Below this speed the car's constant loss fades linearly to zero, so a car at rest feels no force
# (static friction is not modelled; coastdowns end far above it).
STANDSTILL_MPS = 0.1


class CarOnRollers:
    """Loss force of the driven axle and drive line on the rollers, and its inertia as a mass."""

    __slots__ = ("vehicle", "gear", "mass_on_rollers_kg", "c0", "c1", "c2", "_base")

    def __init__(self, vehicle: Vehicle, loss_scale: float = 1.0):
        self.vehicle = vehicle
        r = vehicle.wheels.radius_m
        self.mass_on_rollers_kg = vehicle.wheels.driven_axle_inertia_kg_m2 / (r * r)
        self._base = vehicle.on_rollers.coefficients().scaled(loss_scale).si()
        self.gear = 0
        self.c0, self.c1, self.c2 = self._base

    def set_gear(self, gear: int) -> None:
        """Neutral (0) or a gear; in gear the engine's drag torque acts through the drive line."""
        self.gear = gear
        c0 = self._base[0]
        gb = self.vehicle.gearbox
        if gear > 0 and gb is not None:
            c0 += gb.engine_drag_torque_Nm * gb.ratios[gear - 1] * gb.final_drive / self.vehicle.wheels.radius_m
        self.c0 = c0

    def loss_N(self, v_mps: float) -> float:
        if v_mps <= 0.0:
            return 0.0
        c0 = self.c0 if v_mps >= STANDSTILL_MPS else self.c0 * v_mps / STANDSTILL_MPS
        return c0 + (self.c1 + self.c2 * v_mps) * v_mps
