"""Motion: accelerate, hold, wait, coast, shift, decelerate with. The robot drives where it can (the
car in gear); otherwise the bench motors the car."""

from __future__ import annotations

from maneuver.driver.robot import Reference
from maneuver.model import sequence as m
from maneuver.scheduler.actions.base import DEFAULT_MOTION_TIMEOUT_S, REF_STEP_S, SPEED_REACHED_MPS, Action, Status
from maneuver.scheduler.conditions import compile_condition, describe


def go_to_speed(ctx, target: float, rate: float, hold_s: float) -> None:
    """The robot drives there when it can (in gear); in neutral the bench motors the car there."""
    if ctx.driver_can_drive():
        ctx.drive(ramp_reference(ctx.sig.speed_mps, target, rate, hold_s))
    else:
        ctx.motor_to(target, rate)


class Accelerate(Action):
    def __init__(self, node: m.Accelerate, label: str):
        self.node, self.label = node, label
        self.target = node.speed.value
        self.rate = node.rate.value if node.rate else None
        self.timeout_s = node.timeout.value if node.timeout else None

    def start(self, ctx) -> None:
        rate = self.rate or ctx.info.motoring_accel_mps2
        if self.timeout_s is None:
            self.timeout_s = 60.0 + 2.0 * abs(self.target - ctx.sig.speed_mps) / rate
        self._until = until(self.node, ctx)
        go_to_speed(ctx, self.target, rate, 0.0)

    def update(self, ctx) -> Status:
        v = ctx.sig.speed_mps
        return Status.SUCCEEDED if abs(v - self.target) <= SPEED_REACHED_MPS or self._until() else Status.RUNNING

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s: {self.node.speed.text} not reached"


class Hold(Action):
    """Bring the rollers to the speed, then hold it for the duration (counted once reached)."""

    def __init__(self, node: m.Hold, label: str):
        self.node, self.label = node, label
        self.target = node.speed.value
        self.duration = node.duration.value
        self.timeout_s = node.timeout.value if node.timeout else None
        self._since: float | None = None

    def start(self, ctx) -> None:
        rate = ctx.info.motoring_accel_mps2
        if self.timeout_s is None:
            self.timeout_s = 60.0 + self.duration + 2.0 * abs(self.target - ctx.sig.speed_mps) / rate
        self._since = None
        self._until = until(self.node, ctx)
        go_to_speed(ctx, self.target, rate, self.timeout_s)

    def update(self, ctx) -> Status:
        sig = ctx.sig
        if self._until():
            return Status.SUCCEEDED
        if self._since is None:
            if abs(sig.speed_mps - self.target) <= SPEED_REACHED_MPS:
                self._since = sig.t_s
            return Status.RUNNING
        return Status.SUCCEEDED if sig.t_s - self._since >= self.duration - 1e-9 else Status.RUNNING

    def resume(self, ctx, held_s: float) -> bool:
        if self._since is not None:
            self._since += held_s
        return True


class Wait(Action):
    def __init__(self, node: m.Wait, label: str):
        self.node, self.label = node, label
        self.duration = node.duration.value
        self.timeout_s = self.duration + 1.0

    def update(self, ctx) -> Status:
        return Status.SUCCEEDED if ctx.sig.step_time_s >= self.duration - 1e-9 else Status.RUNNING


class Shift(Action):
    def __init__(self, gear: int | None, label: str):
        self.gear, self.label = gear, label  # None: automatic gear choice

    def start(self, ctx) -> None:
        ctx.shift(self.gear)


class DecelerateWith(Action):
    def __init__(self, node: m.DecelerateWith, label: str):
        self.means, self.label = node.means, label

    def start(self, ctx) -> None:
        ctx.driver.decelerate_with = self.means


class Coast(Action):
    """Let the car roll on the simulated road until the condition holds."""

    def __init__(self, node: m.Coast, label: str):
        self.node, self.label = node, label
        self.timeout_s = node.timeout.value if node.timeout else DEFAULT_MOTION_TIMEOUT_S
        self._until = None

    def start(self, ctx) -> None:
        self._until = compile_condition(self.node.until, ctx.sig)
        ctx.coast()

    def update(self, ctx) -> Status:
        return Status.SUCCEEDED if self._until() else Status.RUNNING

    def timeout_message(self) -> str:
        return f"timeout after {self.timeout_s:g} s waiting for {describe(self.node.until)}"


def _never() -> bool:
    return False


def until(node: m.Accelerate | m.Hold, ctx):
    """The statement's `until` condition over the live signals (never true without one)."""
    return compile_condition(node.until, ctx.sig) if node.until is not None else _never


class ReturnTo(Action):
    """The bench motors the car back to where a statement started, to run it again (the operator's
    repeat, scheduler/console.py)."""

    def __init__(self, v_mps: float, label: str):
        self.target, self.label = v_mps, f"back to {v_mps * 3.6:.1f} km/h to run again: {label}"

    def start(self, ctx) -> None:
        rate = ctx.info.motoring_accel_mps2
        self.timeout_s = 60.0 + 2.0 * abs(self.target - ctx.sig.speed_mps) / rate
        ctx.motor_to(self.target, rate)

    def update(self, ctx) -> Status:
        return Status.SUCCEEDED if abs(ctx.sig.speed_mps - self.target) <= SPEED_REACHED_MPS else Status.RUNNING


def ramp_reference(v0: float, v1: float, rate: float, hold_s: float) -> Reference:
    """A reference from v0 to v1 at `rate`, then v1 for `hold_s` (and beyond)."""
    n_ramp = max(1, int(abs(v1 - v0) / (rate * REF_STEP_S)) + 1)
    ramp = [v0 + (v1 - v0) * min(1.0, i / n_ramp) for i in range(n_ramp + 1)]
    return Reference(ramp + [v1] * (int(hold_s / REF_STEP_S) + 2), REF_STEP_S)
