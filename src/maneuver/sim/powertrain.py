"""Powertrains of the simulated car: engine + clutch + manual gearbox, engine + torque converter +
automatic gearbox, and a single-ratio electric drive. Pure physics (docs/physics.md, PT-1..PT-8).

Each powertrain turns the actuator positions (pedal, clutch, gear or selector) and the wheel speed
into a drive force at the tyre and the inertia that is rigidly coupled to the wheels, advancing its
own states (engine speed, lock-up, shift progress) by one step. This is the hot loop: the module
is compiled by Cython where a C compiler is at hand, with the C types of powertrain.pxd beside it
(docs/performance.md); interpreted, it gives the same numbers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import math
from array import array

if TYPE_CHECKING:  # parameter files are read, never imported, by the plant
    from maneuver.params.powertrain import Engine, Powertrain, ShiftSchedule


RPM_PER_RAD_S = 30.0 / math.pi
LOCKUP_RAMP_S = 0.5
_TABLE_STEP_RPM = 25.0
_RPM = RPM_PER_RAD_S  # a C double when compiled (powertrain.pxd), as the table's step


class EngineMap:
    """Full-load and drag torque against speed, tabulated on a uniform grid for O(1) look-up."""

    def __init__(self, e: Engine):
        self.idle_w = e.idle_rpm / RPM_PER_RAD_S
        self.max_w = e.max_rpm / RPM_PER_RAD_S
        self.inertia = e.inertia_kg_m2
        n = int(e.max_rpm / _TABLE_STEP_RPM) + 2
        self._n = n
        full = [_interp(i * _TABLE_STEP_RPM, e.full_load_rpm, e.full_load_Nm) for i in range(n)]
        drag = [_interp(i * _TABLE_STEP_RPM, e.full_load_rpm, e.drag_Nm) for i in range(n)]
        self._full = array("d", full)
        self._drag = array("d", drag)
        # each cell's rise, subtracted once here rather than at every look-up (the same numbers)
        self._dfull = array("d", [b - a for a, b in zip(full, full[1:])])
        self._ddrag = array("d", [b - a for a, b in zip(drag, drag[1:])])
        self._stall_w = 0.5 * self.idle_w
        # idle governor: corrects a speed error in about 50 ms
        self._k_gov = self.inertia * 20.0

    def curves(self, w: float) -> tuple[float, float]:
        x = w * _RPM / _TABLE_STEP_RPM
        if x <= 0.0:
            return self._full[0], self._drag[0]
        i = int(x)
        if i >= self._n - 1:
            return self._full[self._n - 1], self._drag[self._n - 1]
        f = x - i
        return self._full[i] + f * self._dfull[i], self._drag[i] + f * self._ddrag[i]

    def torque(self, w: float, pedal: float) -> float:
        """PT-1: T = p T_full - (1 - p) T_drag, the idle governor below idle, fuel cut above max;
        below half the idle speed the engine can no longer give torque (it is stalling)."""
        full, drag = self.curves(w)
        stall = self._stall_w
        if w < stall:
            full *= w / stall
        t = pedal * full - (1.0 - pedal) * drag
        if w < self.idle_w:
            gov = self._k_gov * (self.idle_w - w)
            if gov > full:
                gov = full
            if gov > t:
                t = gov
        elif w > self.max_w:
            t = -drag
        return t


def engine_rpm_at(v_mps: float, pt: Powertrain, gear: int, wheel_radius_m: float) -> float:
    """PT-2, PT-4: the engine speed of a locked drive line in a gear, n_e = v N / r x 60 / (2 pi),
    N = N_gear N_final (for an automatic: the gearbox input, the converter's turbine)."""
    return v_mps / wheel_radius_m * pt.ratios[gear - 1] * pt.final_drive * RPM_PER_RAD_S


def road_speed_at(engine_rpm: float, pt: Powertrain, gear: int, wheel_radius_m: float) -> float:
    """DRV-4: PT-2 turned round, the road speed at which a gear turns the engine at `engine_rpm`,
    v = n_e (2 pi / 60) r / N (a shift manoeuvre set by engine speed)."""
    return engine_rpm / RPM_PER_RAD_S * wheel_radius_m / (pt.ratios[gear - 1] * pt.final_drive)


class ShiftLines:
    """PT-6: a shift schedule's up- and downshift lines in vehicle speed, read once from the vehicle
    file (the TCU consults them every physics step)."""

    def __init__(self, s: ShiftSchedule, gears: int):
        self.gears = gears
        self._up = array("d", s.upshift_kmh)
        self._dn = array("d", s.downshift_kmh)
        self._upf = array("d", s.upshift_full_pedal_kmh or s.upshift_kmh)
        self._dnf = array("d", s.downshift_full_pedal_kmh or s.downshift_kmh)

    def gear(self, gear: int, v_kmh: float, pedal: float) -> int:
        """The gear the lines want, from the present gear (hysteresis between the lines), each line
        interpolated between light and full pedal."""
        up, dn, upf, dnf = self._up, self._dn, self._upf, self._dnf
        g = gear if gear > 1 else 1
        while g < self.gears and v_kmh > up[g - 1] + pedal * (upf[g - 1] - up[g - 1]):
            g += 1
        while g > 1 and v_kmh < dn[g - 2] + pedal * (dnf[g - 2] - dn[g - 2]):
            g -= 1
        return g


def _interp(x: float, xs: list[float], ys: list[float]) -> float:
    if x <= xs[0]:
        return ys[0]
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return ys[-1]


class _Base:
    """Actuator inputs shared by every powertrain; set by the driver robot's actuators."""

    kind = ""

    def __init__(self, pt: Powertrain, wheel_radius_m: float):
        self.pt = pt
        self.r = wheel_radius_m
        self.eta = pt.efficiency
        self.pedal = 0.0
        self.clutch = 1.0  # engagement: 1 = pedal released (engaged), 0 = pressed (open)
        self.gear = 0
        self.engine_w = 0.0
        self.locked = True  # the drive line is closed: a direct drive has no clutch or converter to open
        self._n = array("d", [0.0] + [g * pt.final_drive for g in pt.ratios])  # overall ratio by gear, 0 = neutral

    def ratio(self, gear: int) -> float:
        return self._n[gear]

    def drive(self, v: float, a_prev: float, dt: float) -> tuple[float, float]:
        """One physics step: -> (drive force at the tyre N, inertia rigidly coupled to the wheels
        as a mass kg)."""
        raise NotImplementedError

    def _force(self, torque: float, n: float) -> float:
        """PT-3: torque at the gearbox input -> force at the tyre, losses against the power flow."""
        f = torque * n / self.r
        return f * self.eta if f >= 0.0 else f / self.eta

    @property
    def engine_rpm(self) -> float:
        return self.engine_w * RPM_PER_RAD_S


class ManualPowertrain(_Base):
    kind = "manual"

    def __init__(self, pt: Powertrain, wheel_radius_m: float):
        super().__init__(pt, wheel_radius_m)
        self.engine = EngineMap(pt.engine)
        self.engine_w = self.engine.idle_w
        self.locked = False
        self._it = pt.gearbox_inertia_kg_m2
        self._cap = pt.clutch_capacity_Nm
        # the inertia coupled to the wheels in each gear, clutch locked and slipping (per gear once,
        # not per physics step: the same products)
        ie, r2 = self.engine.inertia, self.r * self.r
        self._m_locked = array("d", [(ie + self._it) * n * n / r2 for n in self._n])
        self._m_slip = array("d", [self._it * n * n / r2 for n in self._n])

    def drive(self, v: float, a_prev: float, dt: float) -> tuple[float, float]:
        eng = self.engine
        ie = eng.inertia
        gear = self.gear
        cap = self._cap * self.clutch
        if gear == 0 or cap <= 0.0:
            self.locked = False
            w_e = self.engine_w
            self.engine_w = max(0.0, w_e + eng.torque(w_e, self.pedal) / ie * dt)
            return 0.0, 0.0
        n = self._n[gear]
        r = self.r
        w_in = v / r * n
        locked = self.locked
        w_e = w_in if locked else self.engine_w
        t_e = eng.torque(w_e, self.pedal)
        if locked:
            # PT-2 locked: the engine turns with the wheels; its inertia joins theirs
            t_c = t_e - ie * a_prev * n / r
            if abs(t_c) > cap:
                self.locked = False
            else:
                self.engine_w = w_in
                return self._force(t_e, n), self._m_locked[gear]
        # PT-2 slipping: the clutch passes its capacity, against the slip
        dw = w_e - w_in
        # slipping passes the capacity against the slip; breaking away from lock (no slip yet),
        # in the direction of the torque the clutch was carrying
        t_c = cap if (dw > 0.0 or (dw == 0.0 and t_e >= 0.0)) else -cap
        w_new = w_e + (t_e - t_c) / ie * dt
        if (w_new - w_in) * dw <= 0.0 and abs(t_e) <= cap:
            self.locked = True
            w_new = w_in
        self.engine_w = max(0.0, w_new)
        return self._force(t_c, n), self._m_slip[gear]


class AutomaticPowertrain(_Base):
    """Engine, torque converter with lock-up, and a planetary gearbox shifted by its own TCU.

    The robot sets the selector (gear 0 = N, any other value = D) and the pedal; ``tip`` requests
    a manual up- or downshift, as a tip signal at the steering wheel does (IPEK XiL paper).
    """

    kind = "automatic"

    def __init__(self, pt: Powertrain, wheel_radius_m: float):
        super().__init__(pt, wheel_radius_m)
        self.engine = EngineMap(pt.engine)
        self.engine_w = self.engine.idle_w
        self.tc = pt.torque_converter
        self.selected = 0  # the gear the TCU has engaged
        self.locked = False
        self.manual_gear: int | None = None  # set by tip signals
        self.shift_left_s = 0.0
        self._it = pt.gearbox_inertia_kg_m2
        self._lines = ShiftLines(pt.shift_schedule, len(pt.ratios))
        self._lu_cap = 0.0
        self._lu_max = 2.0 * max(pt.engine.full_load_Nm)

    def tip(self, direction: int) -> None:
        base = self.manual_gear or max(1, self.selected)
        self.manual_gear = min(len(self.pt.ratios), max(1, base + direction))

    def _tcu(self, v_kmh: float) -> int:
        """PT-6: up- and downshift lines in vehicle speed, interpolated between light and full pedal."""
        if self.manual_gear is not None:
            return self.manual_gear
        return self._lines.gear(self.selected, v_kmh, self.pedal)

    def drive(self, v: float, a_prev: float, dt: float) -> tuple[float, float]:
        eng = self.engine
        ie = eng.inertia
        w_e = self.engine_w
        if self.gear == 0:  # selector in N
            self.selected = 0
            self.locked = False
            self.manual_gear = None
            self.engine_w = max(0.0, w_e + eng.torque(w_e, self.pedal) / ie * dt)
            return 0.0, 0.0
        g = self._tcu(v * 3.6)
        if g != self.selected:
            if self.selected != 0:
                self.shift_left_s = self.pt.shift_time_s
            self.selected = g
            self.locked = False
        n = self.ratio(self.selected)
        r2 = self.r * self.r
        w_t = v / self.r * n
        tc = self.tc
        if self.shift_left_s > 0.0:
            self.shift_left_s -= dt
        # PT-5 lock-up clutch: its capacity ramps up over LOCKUP_RAMP_S once the TCU wants it (with
        # 5 km/h of hysteresis), it slips until the engine meets the turbine, then holds
        v_kmh = v * 3.6
        on_speed = tc.lockup_kmh - (5.0 if self._lu_cap > 0.0 else 0.0)
        if self.selected >= tc.lockup_min_gear and v_kmh >= on_speed and self.shift_left_s <= 0.0:
            self._lu_cap = min(self._lu_max, self._lu_cap + self._lu_max * dt / LOCKUP_RAMP_S)
        else:
            self._lu_cap = 0.0
            self.locked = False
        cap = self._lu_cap
        if self.locked:
            t_e = eng.torque(w_t, self.pedal)
            if abs(t_e - ie * a_prev * n / self.r) <= cap:
                self.engine_w = w_t
                return self._force(t_e, n), (ie + self._it) * n * n / r2
            self.locked = False
        t_e = eng.torque(w_e, self.pedal)
        t_t = self.converter_output_Nm(w_e, w_t)
        t_p = tc.capacity_Nm_per_rad2_s2 * w_e * (w_e - w_t)
        dw = w_e - w_t
        t_lu = 0.0
        if cap > 0.0:
            t_lu = cap if dw > 0.0 or (dw == 0.0 and t_e >= 0.0) else -cap
        if self.shift_left_s > 0.0:  # PT-7: torque phase of a shift, the output dips
            t_t *= 0.5
        w_new = w_e + (t_e - t_p - t_lu) / ie * dt
        if cap > 0.0 and (w_new - w_t) * dw <= 0.0 and abs(t_e) <= cap:
            self.locked = True
            w_new = w_t
        self.engine_w = max(0.0, w_new)
        return self._force(t_t + t_lu, n), self._it * n * n / r2

    def converter_output_Nm(self, w_e: float, w_t: float) -> float:
        """PT-5: T_p = K_c w_e (w_e - w_t); the turbine gets TR(SR) T_p, TR falling to 1 at coupling."""
        tc = self.tc
        t_p = tc.capacity_Nm_per_rad2_s2 * w_e * (w_e - w_t)
        if t_p <= 0.0:
            return t_p
        sr = w_t / w_e if w_e > 1e-6 else 0.0
        c = tc.coupling_speed_ratio
        tr = tc.stall_torque_ratio - (tc.stall_torque_ratio - 1.0) * sr / c if sr < c else 1.0
        return tr * t_p


class ElectricPowertrain(_Base):
    """PT-8: a motor on a single ratio; torque limited by T_max and by P_max / w, regeneration."""

    kind = "electric"

    def __init__(self, pt: Powertrain, wheel_radius_m: float):
        super().__init__(pt, wheel_radius_m)
        self.n = pt.ratios[0] * pt.final_drive
        self.t_max = pt.motor_torque_Nm
        self.p_max = pt.motor_power_kW * 1000.0
        self.w_max = pt.motor_max_rpm / RPM_PER_RAD_S
        self.t_regen = pt.regen_torque_Nm
        self.p_regen = pt.regen_power_kW * 1000.0
        self.regen_force_N = 0.0

    def regen_available_N(self, v: float) -> float:
        w = v / self.r * self.n
        if w < 1.0:
            return 0.0
        t = min(self.t_regen, self.p_regen / w)
        return t * self.n / self.r / self.eta  # power flows back through the drive line (PT-3)

    def drive(self, v: float, a_prev: float, dt: float) -> tuple[float, float]:
        w = v / self.r * self.n
        self.engine_w = w
        if w >= self.w_max:
            t_avail = 0.0
        elif w > 1.0:
            t_avail = min(self.t_max, self.p_max / w)
        else:
            t_avail = self.t_max
        t = self.pedal * t_avail if self.gear != 0 else 0.0
        # the motor's inertia is always coupled: it is part of the car's neutral inertia (MASS-1)
        return self._force(t, self.n), 0.0


def build(pt: Powertrain, wheel_radius_m: float):
    return {"manual": ManualPowertrain, "automatic": AutomaticPowertrain,
            "electric": ElectricPowertrain}[pt.type](pt, wheel_radius_m)
