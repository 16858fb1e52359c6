"""The driver robot: follows a speed reference with pedal and brake (or the dyno), and works clutch
and gear lever like a test driver (docs/driver.md).

Longitudinal control (DRV-1): the force the car needs is predicted from the target road load and
the inertia, from the reference's slope a little ahead (preview), and corrected by PI feedback on
the speed error:

    F_req = m_ff (a_ref(t + preview) + Kp e + Ki int(e)) + F_target(v)

and turned into a pedal position through the engine's full-load and drag curves at the present
engine speed and gear (DRV-2), or into a brake (or dyno) force when the car must slow more than
its drag does (DRV-3). What the robot knows is the vehicle's data sheet: test mass, target road
load, gear ratios, engine curves, brake gain. It reads the speed and the engine speed.
"""

from __future__ import annotations

import math

from maneuver.driver.actuators import Actuator, GearLever
from maneuver.params.vehicle import Vehicle
from maneuver.sim.car import CarOnRollers
from maneuver.sim.powertrain import EngineMap, ShiftLines

_MIN_SHIFT_INTERVAL_S = 1.5
_STOPPED_MPS = 0.05
_SYNC_RAD_S = 150.0 / 9.549  # engine and gearbox within 150 rpm: close the clutch
_BITE = 0.35  # clutch position that passes about a third of its capacity
_BLIP = 0.35  # pedal that lifts the engine to the lower gear's speed on a downshift
_HOLD_BRAKE = 0.3  # brake pedal that holds a standing car (against an automatic's creep)


class Reference:
    """A speed reference sampled on a uniform grid (the trace resampled at 10 Hz)."""

    def __init__(self, speeds: list[float], step_s: float, gears: list[int] | None = None):
        self.v = speeds
        self.step = step_s
        self.n = len(speeds)
        self.gear = gears

    def at(self, t: float) -> float:
        x = t / self.step
        if x <= 0.0:
            return self.v[0]
        i = int(x)
        if i >= self.n - 1:
            return self.v[-1]
        v = self.v
        a, b = v[i], v[i + 1]  # (C doubles when compiled: a speed's float)
        return a + (x - i) * (b - a)

    def gear_at(self, t: float) -> int | None:
        if self.gear is None:
            return None
        i = min(self.n - 1, max(0, int(t / self.step + 0.5)))
        return self.gear[i]


class DriverRobot:
    def __init__(self, vehicle: Vehicle, car: CarOnRollers, dt: float):
        self.vehicle = vehicle
        self.car = car
        self.dt = dt
        d = vehicle.driver
        self.tuning = d
        # the tuning the control step reads, once (the hot loop)
        self._preview_s, self._kp, self._ki = d.preview_s, d.kp_per_s, d.ki_per_s2
        pt = vehicle.powertrain
        self.pt = pt
        self.kind = pt.type if pt else "none"
        self.r = vehicle.wheels.radius_m
        self.m_eff = vehicle.effective_mass_kg
        self.roadload = vehicle.road_load.coefficients().si()
        self.engine = EngineMap(pt.engine) if pt is not None and pt.engine is not None else None
        self._lines = ShiftLines(pt.shift_schedule, len(pt.ratios)) if pt is not None and pt.shift_schedule else None
        self.brake_gain_N = car.brake_force_max_N
        self.pedal = Actuator(d.pedal_rate_per_s, d.actuator_delay_s, dt)
        self.brake = Actuator(d.brake_rate_per_s, d.actuator_delay_s, dt)
        self.clutch = Actuator(d.clutch_rate_per_s, d.actuator_delay_s, dt, position=1.0)
        self.lever = GearLever(d.gear_lever_time_s if self.kind == "manual" else 0.0)
        self.decelerate_with = d.decelerate_with
        self.dyno_force_N = 0.0  # braking requested from the dyno (decelerate with dyno)
        # reference and gear policy
        self.ref: Reference | None = None
        self.ref_t0 = 0.0
        self.gear_mode = "neutral"  # "auto" | "neutral" | "fixed"
        self.fixed_gear = 0
        self.open_loop_pedal: float | None = None
        # internal states
        self._integ = 0.0
        self._phase = "drive"  # drive | shift_open | shift_lever | shift_close | launch | stopped
        self._phase_t = 0.0
        self._next_gear = 0
        self._last_shift_t = -1e9
        self.v_ref = 0.0
        self.full_pedal = False
        # per gear (index 0 = neutral), once rather than every control step: the overall ratio and
        # the inertia that turns with the wheels, as a mass at the tyre (the same products)
        self._ratios = [0.0] + [g * pt.final_drive for g in pt.ratios] if pt is not None else [0.0]
        if pt is None or self.kind == "electric":
            self._coupled = [0.0] * len(self._ratios)
        else:
            inertia = pt.gearbox_inertia_kg_m2 + (pt.engine.inertia_kg_m2 if self.engine else 0.0)
            self._coupled = [0.0] + [inertia * n * n / (self.r * self.r) for n in self._ratios[1:]]
        # the data sheet's figures _force_range predicts with, once (the same numbers, the same products)
        self._eta = pt.efficiency if pt is not None else 1.0
        electric = self.kind == "electric"
        self._motor_torque_Nm = pt.motor_torque_Nm if electric else 0.0
        self._motor_power_W = pt.motor_power_kW * 1000.0 if electric else 0.0

    # ---- what sequences ask for ---------------------------------------------------------------
    def follow(self, ref: Reference, t0: float) -> None:
        self.ref, self.ref_t0 = ref, t0
        self.open_loop_pedal = None
        if self.gear_mode == "neutral" and self.kind != "none":
            self.gear_mode = "auto"

    def set_gear_mode(self, mode: str, gear: int = 0) -> None:
        """auto (schedule or TCU), neutral, or a fixed gear (an automatic's manual mode)."""
        self.gear_mode, self.fixed_gear = mode, gear
        if self.kind == "automatic":
            self.car.pt.manual_gear = gear if mode == "fixed" else None

    def put_in_gear_now(self, gear: int, v: float) -> None:
        """Engage a gear at once (a statement while the robot is not driving). At a standstill a
        manual waits in gear with the clutch pressed, as a driver does."""
        self.lever.engaged = self.lever.target = gear if self.kind == "manual" else (1 if gear else 0)
        self.lever._left = 0.0
        waiting = self.kind == "manual" and gear > 0 and v < 1.0
        clutch = 0.0 if waiting else 1.0
        self.clutch.position = clutch
        self.clutch._ring = [clutch] * len(self.clutch._ring)
        self._phase = "drive" if gear and not waiting else "stopped"
        if self.car.pt is not None:
            self.car.pt.clutch = clutch
            self.car.set_gear(self.lever.engaged)
        if self.kind in ("automatic", "electric") and gear > 0 and v < 1.0:
            # foot on the brake before selecting D, as a driver does (an automatic creeps)
            self.brake.position = _HOLD_BRAKE
            self.brake._ring = [_HOLD_BRAKE] * len(self.brake._ring)
            self.car.brake = _HOLD_BRAKE

    def tip(self, direction: int) -> None:
        """A tip signal at the steering wheel: the automatic's TCU shifts one gear (IPEK XiL paper)."""
        self.car.pt.tip(direction)
        self.gear_mode, self.fixed_gear = "fixed", self.car.pt.manual_gear

    def release(self) -> None:
        """Feet off: no pedal, no brake, no dyno braking (a coastdown)."""
        self.ref = None
        self.open_loop_pedal = None
        self.dyno_force_N = 0.0

    # ---- the control step ---------------------------------------------------------------------------
    def update(self, t: float, v: float) -> None:
        dt = self.dt
        car = self.car
        # the gear in the box: the lever's for a manual, the TCU's for an automatic (read over its bus)
        gear_now = car.pt.selected if self.kind == "automatic" else self.lever.engaged
        wanted = self._wanted_gear(t, v)
        pedal_cmd, brake_cmd, clutch_cmd = 0.0, 0.0, 1.0
        self.dyno_force_N = 0.0
        ref = self.ref
        if ref is not None or self.open_loop_pedal is not None:
            f_req, v_ref = self._force_request(t, v, gear_now)
            pedal_cmd, brake_cmd = self._pedal_and_brake(f_req, v, gear_now)
            if self.open_loop_pedal is not None:
                pedal_cmd, brake_cmd = self.open_loop_pedal, 0.0
                self.dyno_force_N = 0.0
        else:
            v_ref = v
        if ref is not None and v < 0.3 and self._standing(t):
            pedal_cmd = 0.0  # standing: hold the car (against an automatic's creep)
            if self.decelerate_with == "dyno":
                self.dyno_force_N = max(self.dyno_force_N, 0.5 * self.m_eff)
            else:
                brake_cmd = max(brake_cmd, _HOLD_BRAKE)
        self.v_ref = v_ref
        # clutch and lever: the manual gearbox's choreography
        if self.kind == "manual":
            pedal_cmd, clutch_cmd = self._manual(t, v, v_ref, wanted, pedal_cmd)
        else:
            if wanted != self.lever.target:
                self.lever.select(wanted)
        pedal = self.pedal.follow(pedal_cmd)
        self.full_pedal = pedal >= 0.99
        car.brake = self.brake.follow(brake_cmd)
        if car.pt is not None:
            car.pt.pedal = pedal
            car.pt.clutch = self.clutch.follow(clutch_cmd)
            car.set_gear(self.lever.step(dt))

    def _standing(self, t: float) -> bool:
        """The reference stands now and for the look-ahead plus the brake's release time."""
        tr = t - self.ref_t0
        ref = self.ref
        return ref.at(tr) <= 0.0 and ref.at(tr + self._preview_s + 0.3) <= 0.0

    # ---- longitudinal control -----------------------------------------------------------------------
    def _force_request(self, t: float, v: float, gear: int) -> tuple[float, float]:
        ref = self.ref
        if ref is None:
            return 0.0, v
        tr = t - self.ref_t0
        v_ref = ref.at(tr)
        tp = tr + self._preview_s
        a_ref = (ref.at(tp + 0.25) - ref.at(tp - 0.25)) / 0.5
        e = v_ref - v
        m_ff = self.m_eff + self._coupled_mass(gear)
        a0, a1, a2 = self.roadload
        f_rl = a0 + (a1 + a2 * v) * v if v > _STOPPED_MPS else 0.0
        a_cmd = a_ref + self._kp * e + self._ki * self._integ
        # anti-windup: integrate only while neither pedal nor brake is at its stop, and not shifting
        saturated = (self.pedal.position >= 0.99 and e > 0) or (self.brake.position >= 0.99 and e < 0)
        if not saturated and self._phase == "drive" and not (v_ref <= 0.0 and v < 0.3):
            self._integ += e * self.dt
        if v_ref <= 0.0 and v < 0.3:
            self._integ = 0.0
        return m_ff * a_cmd + f_rl, v_ref

    def _coupled_mass(self, gear: int) -> float:
        return self._coupled[gear]

    def _pedal_and_brake(self, f_req: float, v: float, gear: int) -> tuple[float, float]:
        """DRV-2/3: the pedal that gives F_req in this gear; the brake for what drag cannot do."""
        f_full, f_zero = self._force_range(v, gear)
        if f_req >= f_zero:
            span = f_full - f_zero
            pedal = (f_req - f_zero) / span if span > 1e-6 else 0.0
            return min(1.0, max(0.0, pedal)), 0.0
        need = f_zero - f_req
        if self.decelerate_with == "dyno":
            self.dyno_force_N = need
            return 0.0, 0.0
        brake = need / self.brake_gain_N if self.brake_gain_N > 0.0 else 0.0
        return 0.0, min(1.0, brake)

    def _force_range(self, v: float, gear: int) -> tuple[float, float]:
        """Tyre force at full and at zero pedal, as the data sheet predicts it."""
        pt = self.pt
        if pt is None or gear == 0:
            return 0.0, 0.0
        eta = self._eta
        if self.kind == "electric":
            n = self._ratios[1]  # its single gear
            w = v / self.r * n
            t_avail = min(self._motor_torque_Nm, self._motor_power_W / w) if w > 1.0 else self._motor_torque_Nm
            return t_avail * n / self.r * eta, 0.0
        n = self._ratios[gear]
        w = max(v / self.r * n, self.engine.idle_w)
        full, drag = self.engine.curves(w)
        k = n / self.r
        if self.kind == "automatic" and not self.car.pt.locked:
            # through the open converter (PT-5): at zero pedal the idling engine makes the car creep
            # (or drags it a little when coasting); at full pedal the engine torque at its present
            # speed is multiplied by the torque ratio
            pt = self.car.pt
            w_t = v / self.r * n
            w_e = max(pt.engine_w, self.engine.idle_w)
            full, _ = self.engine.curves(w_e)
            t_zero = pt.converter_output_Nm(self.engine.idle_w, w_t)
            sr = min(1.0, w_t / w_e)
            tc = pt.tc
            tr = max(1.0, tc.stall_torque_ratio - (tc.stall_torque_ratio - 1.0) * sr / tc.coupling_speed_ratio)
            return full * tr * k * eta, (t_zero * k * eta if t_zero > 0 else t_zero * k / eta)
        return full * k * eta, -drag * k / eta

    # ---- gears ------------------------------------------------------------------------------------
    def _wanted_gear(self, t: float, v: float) -> int:
        mode = self.gear_mode
        if mode == "neutral" or self.pt is None:
            return 0
        if mode == "fixed":
            return self.fixed_gear
        if self.kind == "electric":
            return 1
        if self.kind == "automatic":
            return 1  # D: the TCU chooses
        if self.ref is not None and self.ref.gear is not None:  # the trace's own gear table
            return self.ref.gear_at(t - self.ref_t0)
        return self.schedule_gear(v)

    def schedule_gear(self, v: float) -> int:
        return self._lines.gear(self.lever.target, v * 3.6, self.pedal.position)

    def _manual(self, t: float, v: float, v_ref: float, wanted: int, pedal: float) -> tuple[float, float]:
        """Clutch and lever for a manual gearbox: move off, shift, and stop (a state machine)."""
        lever = self.lever
        moving_off = v_ref > 0.1 or (self.open_loop_pedal or 0.0) > 0.0
        phase = self._stopping(v, v_ref, moving_off)
        if phase == "stopped":
            return self._stopped(t, v, v_ref, wanted, moving_off)
        if phase == "launch":
            frac = (t - self._phase_t) / self.tuning.launch_time_s
            if frac >= 1.0 or self.car.pt.locked:
                self._phase = "drive"
                return pedal, 1.0
            # hold the engine a little above idle while the clutch bites
            return max(pedal, 0.18), min(1.0, 0.25 + 0.75 * frac)
        if phase == "drive":
            if wanted == 0:
                lever.select(0)
                return pedal, 1.0
            if lever.target == 0:
                self._phase = "stopped"
                return 0.0, 0.0
            if not self._shift_begins(t, v, v_ref, wanted):
                return pedal, 1.0
            phase = "shift_open"
        if phase == "shift_open":
            # clutch down and pedal up, then move the lever
            if self.clutch.position <= 0.02:
                lever.select(self._next_gear)
                self._phase = "shift_lever"
            return 0.0, 0.0
        if phase == "shift_lever":
            if not lever.moving:
                self._phase, self._phase_t = "shift_close", t
            return 0.0, 0.0
        return self._shift_close(v, pedal)

    def _stopping(self, v: float, v_ref: float, moving_off: bool) -> str:
        """-> the phase, "stopped" once the car is too slow for its gear: below the speed where first
        gear would stall the engine, the clutch opens."""
        lever = self.lever
        phase = self._phase
        if lever.target > 0 and phase in ("drive", "launch"):
            n = self._ratios[lever.target]
            w_in = v / self.r * n
            idle = self.engine.idle_w
            slowing = not moving_off or v_ref < v
            if phase == "drive" and ((w_in < 1.05 * idle and slowing) or w_in < 0.6 * idle):
                self._phase = "stopped"  # clutch in before the engine stalls; roll to a stop or move off
                phase = "stopped"
        return phase

    def _stopped(self, t: float, v: float, v_ref: float, wanted: int, moving_off: bool) -> tuple[float, float]:
        lever = self.lever
        # move off only when the reference pulls ahead of the car, not while it slows to a stop
        if moving_off and wanted > 0 and (v_ref >= v or self.open_loop_pedal):
            # move off in first whatever gear comes next; if still rolling, in the gear that fits
            lever.select(1 if v < 2.0 else self.schedule_gear(v))
            if not lever.moving:
                self._phase, self._phase_t = "launch", t
            return 0.0, 0.0
        if v < _STOPPED_MPS and not moving_off:
            lever.select(0)
            return 0.0, 1.0 if lever.engaged == 0 else 0.0
        return 0.0, 0.0

    def _shift_begins(self, t: float, v: float, v_ref: float, wanted: int) -> bool:
        """In drive: does a shift to the wanted gear begin now (clutch down first)?"""
        lever = self.lever
        slowing_to_stop = wanted == 1 and lever.target > 1 and v_ref < v and self.gear_mode != "fixed"
        if wanted != lever.target and not slowing_to_stop and t - self._last_shift_t >= _MIN_SHIFT_INTERVAL_S:
            self._next_gear = wanted
            self._phase, self._phase_t = "shift_open", t
            self._last_shift_t = t
            return True
        return False

    def _shift_close(self, v: float, pedal: float) -> tuple[float, float]:
        """Bring the engine to the new gear's speed on the clutch's bite point (a blip of the pedal on
        a downshift), then let the clutch in while the pedal comes back."""
        n = self.pt.ratios[self.lever.engaged - 1] * self.pt.final_drive
        dw = self.car.pt.engine_w - v / self.r * n
        if abs(dw) > _SYNC_RAD_S and self.clutch.position < 0.9:
            if dw < 0.0:  # downshift: clutch open, blip the engine up to the new gear's speed
                return (1.0 if dw < -3.0 * _SYNC_RAD_S else _BLIP), 0.0
            return 0.0, _BITE  # upshift: the slipping clutch pulls the engine down
        if self.clutch.position >= 0.98:
            self._phase = "drive"
        return pedal, 1.0

    @property
    def shifting(self) -> bool:
        return self._phase in ("shift_open", "shift_lever", "shift_close")

    @property
    def phase(self) -> str:
        return self._phase


def reference_from_trace(time_s, speed_mps, gear=None, step_s: float = 0.1) -> Reference:
    """Resample a trace on a uniform grid once, so the hot loop looks it up by index."""
    import numpy as np

    n = int(math.floor(float(time_s[-1]) / step_s + 1e-9)) + 1
    grid = np.arange(n) * step_s
    v = np.interp(grid, time_s, speed_mps).tolist()
    g = None
    if gear is not None:
        idx = np.clip(np.searchsorted(time_s, grid, side="right") - 1, 0, len(gear) - 1)
        g = [int(x) for x in np.asarray(gear)[idx]]
    return Reference(v, step_s, g)
