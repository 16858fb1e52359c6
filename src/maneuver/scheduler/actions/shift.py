"""One shift of a gear-shift campaign under set conditions (the IPEK XiL paper)."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.record.measurements import ShiftRecord
from maneuver.scheduler.actions.base import Action, Status
from maneuver.scheduler.actions.motion import ramp_reference
from maneuver.sim.powertrain import road_speed_at

JERK_STEP_S = 0.01  # jerk is differentiated on a 100 Hz grid


class ShiftManoeuvre(Action):
    """The IPEK XiL paper's shift campaign, one shift: reach the speed in the start gear (decelerating with the
    dyno), hold it, apply the pedal, shift, and measure until the clutch is locked again."""

    SETTLE_S = 1.0
    PEDAL_S = 0.5
    AFTER_S = 0.5

    def __init__(self, node: m.ShiftManoeuvre, label: str, index: int):
        self.node, self.label, self.index = node, label, index
        self.timeout_s = node.timeout.value if node.timeout else 120.0

    def start(self, ctx) -> None:
        d = ctx.driver
        self.rec = ShiftRecord(self.index, self.node.gear_from, self.node.gear_to)
        self.v_start = self.start_speed(d)
        self._stage = "approach"
        self._since = None
        self._prev_decel = d.decelerate_with
        self._prev_mode = (d.gear_mode, d.fixed_gear)
        d.decelerate_with = "dyno"
        d.set_gear_mode("fixed", self.node.gear_from)
        ctx.drive(ramp_reference(ctx.sig.speed_mps, self.v_start, 1.5, self.timeout_s))
        self._a_hist = [0.0] * 5
        self._a_prev = None
        self._next_jerk_t = ctx.sig.t_s

    def start_speed(self, driver) -> float:
        """The speed the manoeuvre starts from: as written, or the one at which gear A turns the
        engine at the written engine speed (DRV-4, the data sheet's ratios and wheel radius)."""
        at = self.node.speed
        if at.dimension != "rotational_speed":
            return at.value
        return road_speed_at(at.value, driver.pt, self.node.gear_from, driver.r)

    def _jerk(self, ctx) -> float | None:
        """da/dt on a fixed 100 Hz grid, after a 50 ms moving average, so it does not depend on the
        control step. None between grid points."""
        t = ctx.sig.t_s
        if t + 1e-9 < self._next_jerk_t:
            return None
        self._next_jerk_t = t + JERK_STEP_S
        h = self._a_hist
        h.pop(0)
        h.append(ctx.sig.accel_mps2)
        a = sum(h) / len(h)
        j = None if self._a_prev is None else (a - self._a_prev) / JERK_STEP_S
        self._a_prev = a
        return j

    def update(self, ctx) -> Status:
        sig, d, rec = ctx.sig, ctx.driver, self.rec
        jerk = self._jerk(ctx)
        if self._stage == "approach":
            ok = (abs(sig.speed_mps - self.v_start) < 0.3 / 3.6 and sig.gear == self.node.gear_from
                  and not d.shifting and d.phase == "drive")
            if not ok:
                self._since = None
            elif self._since is None:
                self._since = sig.t_s
            elif sig.t_s - self._since >= self.SETTLE_S:
                self._stage, self._t = "pedal", sig.t_s
                rec.speed_start_kmh = sig.speed_mps * 3.6
                rec.engine_rpm_start = sig.engine_rpm
                d.open_loop_pedal = self.node.pedal.value
            return Status.RUNNING
        if self._stage == "pedal":
            if sig.t_s - self._t >= self.PEDAL_S:
                rec.t_request_s = sig.t_s
                rec.speed_before_kmh = sig.speed_mps * 3.6
                rec.engine_rpm_before = sig.engine_rpm
                if d.kind == "automatic":
                    d.tip(1 if self.node.gear_to > self.node.gear_from else -1)
                else:
                    d.set_gear_mode("fixed", self.node.gear_to)
                self._stage = "shifting"
            return Status.RUNNING
        if jerk is not None and abs(jerk) > rec.peak_jerk_mps3:
            rec.peak_jerk_mps3 = abs(jerk)
        if self._stage == "shifting":
            if sig.gear == self.node.gear_to and not d.shifting and ctx.vehicle_locked():
                rec.shift_time_s = sig.t_s - rec.t_request_s
                rec.speed_after_kmh = sig.speed_mps * 3.6
                rec.engine_rpm_after = sig.engine_rpm
                self._stage, self._t = "after", sig.t_s
            return Status.RUNNING
        if sig.t_s - self._t >= self.AFTER_S:
            rec.complete = True
            return Status.SUCCEEDED
        return Status.RUNNING

    def end(self, ctx, status: Status) -> None:
        d = ctx.driver
        d.open_loop_pedal = None
        d.decelerate_with = self._prev_decel
        # the campaign leaves the robot's gear choice as it found it
        mode, gear = self._prev_mode
        d.set_gear_mode(mode, gear)
        ctx.shift_done(self.rec)

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s in the shift manoeuvre (stage: {self._stage})"
