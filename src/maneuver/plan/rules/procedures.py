"""Bench procedures (docs/procedures.md): loss calibrations, the dyno setting, another car."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.model.constants import DEFAULT_BAND_WIDTH_MPS, RUN_UP_MPS
from maneuver.params.vehicle import load_vehicle
from maneuver.plan.context import Context


def _on_unloaded_rollers(c: Context, node) -> None:
    if not c.unloaded:
        c.error(node.span, "a loss calibration runs on unloaded rollers: the sequence needs 'vehicle none'",
                "calibrate in a sequence of its own, then name its calibration.toml with 'calibration \"FILE\"'")


def _speed_range(c: Context, hi: m.Quantity, lo: m.Quantity) -> bool:
    ok = c.dim(hi, "speed", "the highest speed") & c.dim(lo, "speed", "the lowest speed")
    if ok:
        c.speed_ok(hi, "the highest speed")
    return ok


def _between_speeds(c: Context, hi: m.Quantity, lo: m.Quantity) -> bool:
    if lo.value <= 0.0 or lo.value >= hi.value:
        c.error(lo.span, f"the calibration runs between two speeds above zero: {lo.text} must be below {hi.text}")
        return False
    return True


def calibrate_coastdown(c: Context, node: m.CalibrateCoastdown) -> None:
    """Mode 1: the unloaded rollers coast down against a constant force."""
    _on_unloaded_rollers(c, node)
    hi, lo = node.v_start, node.v_end
    if "force_control" not in c.capabilities:
        c.error(node.span, f"mode 1 imposes a force: the bench '{c.bench_name}' has no force control",
                "use 'calibrate losses at speeds ...' (mode 2)")
    if c.dim(node.brake_force, "force", "the imposed force"):
        c.positive(node.brake_force, "the imposed force")
        if c.bench is not None and node.brake_force.value > c.bench.machine.force_limit_N:
            c.error(node.brake_force.span, f"{node.brake_force.text} is above the machine's force limit")
    if node.band_width is not None and c.dim(node.band_width, "speed", "the band width"):
        c.positive(node.band_width, "the band width")
    if _speed_range(c, hi, lo):
        run_up = m.Quantity(hi.value + RUN_UP_MPS, "speed", f"{(hi.value + RUN_UP_MPS) * 3.6:g} km/h", hi.span)
        c.speed_ok(run_up, "mode 1 motors 5 km/h above V1, to")
        width = node.band_width.value if node.band_width is not None and node.band_width.dimension == "speed" \
            else DEFAULT_BAND_WIDTH_MPS
        if width > 0 and (hi.value - lo.value) / width < 3.0 - 1e-9:
            c.error(node.span, "a quadratic loss curve needs at least three bands",
                    "widen the speed range or narrow the bands ('in bands of 5 km/h')")
        _between_speeds(c, hi, lo)
    c.timeout(node.timeout)
    c.last_speed = None


def calibrate_speeds(c: Context, node: m.CalibrateSpeeds) -> None:
    """Mode 2: the unloaded rollers held at a series of speeds."""
    _on_unloaded_rollers(c, node)
    hi, lo = node.v_high, node.v_low
    if c.dim(node.step, "speed", "the speed step"):
        c.positive(node.step, "the speed step")
    if node.dwell is not None and c.dim(node.dwell, "time", "the hold time"):
        c.positive(node.dwell, "the hold time")
    if _speed_range(c, hi, lo) and _between_speeds(c, hi, lo) and node.step.dimension == "speed" \
            and node.step.value > 0 and (hi.value - lo.value) / node.step.value < 2.0 - 1e-9:
        c.error(node.step.span, "a quadratic loss curve needs at least three speeds")
    c.timeout(node.timeout)
    c.last_speed = None


def _not_physical(c: Context, node) -> bool:
    if c.physical:
        c.error(node.span, "with 'road load physical' the bench simulates the road from physics, not from "
                           "dyno set coefficients: a dyno setting would do nothing",
                "set the road load in coefficients (the default) for a road-load setting")
        return False
    return True


def set_dyno(c: Context, node: m.SetDyno) -> None:
    if not _not_physical(c, node):
        return
    for q, dim, name in zip(node.coefficients, ("force", "force_per_speed", "force_per_speed2"), ("f0", "f1", "f2")):
        if q is not None:
            c.dim(q, dim, f"the dyno's {name}")
    if node.base == "target minus measured" and not c.coastdown_seen:
        c.error(node.span, "'set dyno target minus measured' takes the car's losses from a coastdown "
                           "before it in the step", "coast down with 'set dyno zero' first")


def adjust_dyno(c: Context, node: m.AdjustDyno) -> None:
    if _not_physical(c, node) and not c.coastdown_seen:
        c.error(node.span, "'adjust dyno' corrects the setting from a coastdown before it in the step")


def change_car(c: Context, node: m.ChangeCar) -> None:
    """Another car on the rollers, at rest, for what follows: the bench keeps its setting."""
    _put_on_rollers(c, node)
    c.last_speed = m.Quantity(0.0, "speed", "0 km/h", node.span)
    c.gear = "neutral"


def _put_on_rollers(c: Context, node: m.ChangeCar) -> None:
    path = c.input_file(node.path, node.path_span, "vehicle file")
    if path is None:
        return
    if c.physical:
        c.error(node.span, "'change car' keeps the bench's setting, which 'road load physical' does not use: "
                           "the road physics would stay the first car's")
        return
    if not c.single_axle or "change_car" not in c.capabilities:
        c.error(node.span, f"'change car' is built for the virtual single-axle bench; '{c.bench_name}' is not one",
                "on a real bench, put the other car on the rollers between two runs")
        return
    car = c.collect(load_vehicle, path)
    if car is None:
        return
    if car.physical is not None and car.physical.driven_axle == "both":
        c.error(node.path_span, f"the vehicle '{car.name}' drives both axles: not on a single-axle bench")
    c.cars[node.path] = car
    c.car = car
