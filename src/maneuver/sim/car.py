# cython: boundscheck=False, wraparound=False
# (compiled: no index checks; an index here lies within its array by construction, and the arrays that come
# from outside are checked where they come in, in wheel_forces_into)
"""The simulated car standing on the rollers: what it resists with, what it drives with, and what
turns with it. Pure physics, no clock and no bench (docs/physics.md, CAR-1..CAR-4). The virtual
bench and the tests use it; a real bench has the real car instead.

Its actuator inputs (pedal, brake, clutch, gear) are written by the driver robot's actuators.
"""

from __future__ import annotations

from array import array
from typing import TYPE_CHECKING

from maneuver.sim import powertrain as ptm

if TYPE_CHECKING:  # parameter files are read, never imported, by the plant
    from maneuver.params.vehicle import Vehicle

# Below this speed the car's constant loss fades linearly to zero, so a car at rest feels no force,
# and a brake holds the car statically: it takes up the drive force up to its own (CAR-3).
STANDSTILL_MPS = 0.1
_STILL = STANDSTILL_MPS  # the same, a C double when compiled (car.pxd): compared every physics step


def brake_force_on_rollers_N(vehicle: Vehicle, all_wheels: bool) -> float:
    """CAR-3: the service brakes' force the rollers feel: only the driven axle's on a single-axle
    bench, every wheel's when every wheel stands on a roller (4x4, 4x2)."""
    b = vehicle.brakes
    if b is None:
        return 0.0
    return b.max_force_N * (1.0 if all_wheels else b.driven_axle_share)


class CarOnRollers:
    """The car as the single-axle bench carries it (compiled with car.pxd's C types: the hot loop)."""

    def __init__(self, vehicle: Vehicle, loss_scale: float = 1.0):
        self.vehicle = vehicle
        r = vehicle.wheels.radius_m
        self.mass_on_rollers_kg = vehicle.neutral_inertia_on_rollers_kg
        self.c0, self.c1, self.c2 = vehicle.losses_on_rollers().scaled(loss_scale).si()
        self.pt = ptm.build(vehicle.powertrain, r) if vehicle.powertrain else None
        self._electric = self.pt is not None and self.pt.kind == "electric"
        self.brake_force_max_N = brake_force_on_rollers_N(vehicle, all_wheels=False)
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
        c0 = self.c0 if v_mps >= _STILL else self.c0 * v_mps / _STILL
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
            if v < _STILL:  # at a standstill the brake holds: static, up to its force
                fb = min(fb, max(0.0, f))
            if self._electric:  # CAR-4: regeneration takes what it can of the driven axle's share
                ept = self.pt
                regen = min(fb, ept.regen_available_N(v))
                ept.regen_force_N = regen
            self.brake_force_N = fb
            f -= fb
        else:
            self.brake_force_N = 0.0
            if self._electric:
                ept = self.pt
                ept.regen_force_N = 0.0
        return f, m


def driven_wheels(vehicle: Vehicle) -> list[bool]:
    """Front left, front right, rear left, rear right: which wheels the powertrain drives."""
    ph = vehicle.physical
    return [ph.driven_axle in ("front", "both")] * 2 + [ph.driven_axle in ("rear", "both")] * 2


def wheel_mass_kg(vehicle: Vehicle) -> float:
    """Each driven wheel's own rotating inertia as a mass at the tyre (a data-sheet value; an electric
    motor's inertia stays with the powertrain: it turns with the mean of the driven wheels)."""
    r = vehicle.wheels.radius_m
    return vehicle.wheels.driven_axle_inertia_kg_m2 / (r * r) / sum(driven_wheels(vehicle))


class FourWheelCar:
    """The simulated car with its four wheels each on its own roller (a 4x4 bench) or in pairs (4x2).

    The powertrain's drive force is shared by the driven axles (equally when both are driven) and,
    through each axle's differential, equally between its two wheels (an open differential passes the
    same torque to both sides, whatever their speeds). The service brake acts per wheel, front and
    rear in the ratio of the static axle loads; `extra_brake` holds a pressure per wheel set by the
    sequence (a blocked wheel). CAR-5. Compiled with car.pxd's C types: per-wheel state in arrays.
    """

    def __init__(self, vehicle: Vehicle):
        self.vehicle = vehicle
        self.inner = CarOnRollers(vehicle)
        ph = vehicle.physical
        self.driven = driven_wheels(vehicle)
        n = sum(self.driven)
        self._driven = array("d", [1.0 if d else 0.0 for d in self.driven])
        self.wheel_mass_kg = wheel_mass_kg(vehicle)
        # what else turns with the driven wheels in neutral (an electric motor), per driven wheel
        self.coupled_mass_kg = (vehicle.neutral_inertia_on_rollers_kg - n * self.wheel_mass_kg) / n
        self.brake_max_N = brake_force_on_rollers_N(vehicle, all_wheels=True)
        share = ph.front_axle_load_share
        self._brake_share = array("d", [share / 2, share / 2, (1 - share) / 2, (1 - share) / 2])
        self.extra_brake = array("d", [0.0, 0.0, 0.0, 0.0])  # written per wheel by the sequence
        self._extra_brake = self.extra_brake  # (compiled: a typed view of the same numbers)
        c0, c1, c2 = vehicle.losses_on_rollers().si()
        self._l0, self._l1, self._l2 = c0 / 4, c1 / 4, c2 / 4  # the car's own losses on the rollers, per wheel
        self.n_driven = n
        self.coupled_now_kg = self.coupled_mass_kg
        # each wheel's own loss and service brake of the last wheel_forces_into (N; the bench's EN-1)
        self.own_loss_N = array("d", bytes(32))
        self.brake_N = array("d", bytes(32))

    # the driver robot's view is the single-body car's: same powertrain, same pedals
    @property
    def pt(self):
        return self.inner.pt

    @property
    def gear(self) -> int:
        return self.inner.gear

    def set_gear(self, gear: int) -> None:
        self.inner.set_gear(gear)

    @property
    def brake(self) -> float:
        return self.inner.brake

    @brake.setter
    def brake(self, value: float) -> None:
        self.inner.brake = value

    @property
    def brake_force_max_N(self) -> float:
        return self.brake_max_N

    @property
    def engine_rpm(self) -> float:
        return self.inner.engine_rpm

    def wheel_forces(self, speeds, a: float, dt: float) -> tuple[list[float], list[float]]:
        """CAR-5 for the wheel speeds given: (drive minus brake minus own loss at each tyre N, the
        braking force that holds each standing wheel N); see wheel_forces_into."""
        v, out, hold = array("d", speeds), array("d", bytes(32)), array("d", bytes(32))
        self.wheel_forces_into(v, a, dt, out, hold)
        return list(out), list(hold)

    def wheel_forces_into(self, speeds, a: float, dt: float, out, hold) -> None:
        """CAR-5: drive minus brake minus own loss at each tyre (N) into `out`, for the wheel speeds
        given, and for a standing wheel the braking force that holds it into `hold` (static friction:
        the bench decides); each wheel's own loss and its service brake on a turning wheel into
        own_loss_N and brake_N. Four wheels, in arrays of doubles."""
        if len(speeds) < 4 or len(out) < 4 or len(hold) < 4:  # (indices are not checked when compiled)
            raise ValueError("four wheels: speeds, out and hold need four values each")
        inner = self.inner
        drv = self._driven
        v_sum = 0.0
        for i in range(4):
            if drv[i] != 0.0:
                v_sum += speeds[i]
        v_carrier = v_sum / self.n_driven
        pt = inner.pt
        if pt is not None:
            f_drive, m_gear = pt.drive(v_carrier, a, dt)
        else:
            f_drive = m_gear = 0.0
        self.coupled_now_kg = self.coupled_mass_kg + m_gear / self.n_driven  # per driven wheel
        per = f_drive / self.n_driven
        l0, l1, l2 = self._l0, self._l1, self._l2
        brake, share, extra, b_max = inner.brake, self._brake_share, self._extra_brake, self.brake_max_N
        own, braking = self.own_loss_N, self.brake_N
        for i in range(4):
            v = speeds[i]
            f = per if drv[i] != 0.0 else 0.0
            b = brake * share[i] + extra[i] * 0.5
            fb = b * b_max if b > 0.0 else 0.0
            if v < _STILL:  # a standing wheel: the brake holds it, up to its force
                hold[i] = fb
                braking[i] = 0.0
            else:
                hold[i] = 0.0
                braking[i] = fb
                f -= fb
            loss = 0.0
            if v > 0.0:
                c0 = l0 if v >= _STILL else l0 * v / _STILL
                loss = c0 + (l1 + l2 * v) * v
                f -= loss
            own[i] = loss
            out[i] = f
