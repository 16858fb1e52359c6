"""Statements that move the rollers or the gear lever: accelerate, hold, wait, coast, shift."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.plan.context import Context


def accelerate(c: Context, node: m.Accelerate) -> None:
    c.timeout(node.timeout)
    c.speed_ok(node.speed, "the target speed")
    if c.dim(node.rate, "acceleration", "the acceleration"):
        c.positive(node.rate, "the acceleration")
    if node.until is not None:
        c.condition(node.until)
    c.last_speed = node.speed


def hold(c: Context, node: m.Hold) -> None:
    c.timeout(node.timeout)
    c.speed_ok(node.speed, "the hold speed")
    if c.dim(node.duration, "time", "the hold duration"):
        c.positive(node.duration, "the hold duration")
    if node.until is not None:
        c.condition(node.until)
    c.last_speed = node.speed


def wait(c: Context, node: m.Wait) -> None:
    if c.dim(node.duration, "time", "the wait"):
        c.positive(node.duration, "the wait")


def coast(c: Context, node: m.Coast) -> None:
    c.timeout(node.timeout)
    c.condition(node.until)
    c.last_speed = None  # where a coast ends is known only at run time


def shift_neutral(c: Context, node: m.ShiftNeutral) -> None:
    c.gear = "neutral"


def shift_gear(c: Context, node: m.ShiftGear) -> None:
    c.gear = "in gear"
    veh = c.car
    if veh is not None and veh.gears == 0:
        what = ("has a single-ratio electric drive: use 'shift auto' to drive, 'shift neutral' to coast"
                if veh.powertrain is not None else "has no gearbox in its file; only 'shift neutral' is possible")
        c.error(node.span, f"the vehicle '{veh.name}' {what}")
    elif veh is not None and not 1 <= node.gear <= veh.gears:
        c.error(node.span, f"gear {node.gear} does not exist: the vehicle has gears 1 to {veh.gears}")
