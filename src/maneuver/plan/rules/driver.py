"""Statements the driver robot carries out: drive cycles, shift manoeuvres, 'shift auto', braking."""

from __future__ import annotations

import difflib

from maneuver import cycles
from maneuver.errors import SourceError
from maneuver.model import sequence as m
from maneuver.plan.context import Context, a
from maneuver.sim.powertrain import engine_rpm_at, road_speed_at


def shift_auto(c: Context, node: m.ShiftAuto) -> None:
    c.needs_driver(node, "'shift auto'")
    c.gear = "in gear"


def decelerate_with(c: Context, node: m.DecelerateWith) -> None:
    c.needs_driver(node, "'decelerate with'")


def drive_cycle(c: Context, node: m.DriveCycle) -> None:
    end = _cycle(c, node)
    c.last_speed = None if end is None else m.Quantity(end, "speed", f"{end * 3.6:g} km/h", node.span)
    c.gear = "in gear"  # the robot puts the car in gear to drive a trace


def _cycle(c: Context, node: m.DriveCycle) -> float | None:
    """-> the trace's last speed, for what follows it."""
    veh, bench = c.car, c.bench
    c.needs_driver(node, "drive cycle")
    if node.repeat < 1:
        c.error(node.span, "repeat needs a count of at least 1")
    trace = _trace(c, node)
    if trace is None or not _phase(c, node):
        return None
    if trace.gear is not None and veh is not None and veh.powertrain is not None:
        bad = sorted({int(g) for g in trace.gear if not 0 <= g <= veh.gears})
        if bad:
            c.error(node.cycle_span, f"the trace's gear column uses gear(s) {', '.join(map(str, bad))}, "
                                     f"but the vehicle has gears 1 to {veh.gears} (0 is neutral)")
    if bench is not None and trace.max_kmh > bench.machine.speed_limit_kmh:
        c.error(node.cycle_span, f"the trace reaches {trace.max_kmh:.1f} km/h, above the bench's speed limit")
    return float(trace.speed_mps[-1])


def _trace(c: Context, node: m.DriveCycle):
    """The trace of a shipped cycle or of a file, or None after an error."""
    try:
        if node.is_file:
            path = c.input_file(node.cycle, node.cycle_span, "trace file")
            return cycles.load(path) if path is not None else None
        if node.cycle not in cycles.SHIPPED:
            close = difflib.get_close_matches(node.cycle, list(cycles.SHIPPED), n=1, cutoff=0.4)
            c.error(node.cycle_span, f"unknown drive cycle '{node.cycle}'",
                    f"did you mean '{close[0]}'?" if close else "shipped cycles: " + ", ".join(cycles.SHIPPED))
            return None
        return cycles.shipped(node.cycle)
    except SourceError as e:
        c.errors.append(e)
        return None


def _phase(c: Context, node: m.DriveCycle) -> bool:
    """The phase driven, if one is named, is one of the cycle's."""
    if node.phase is None:
        return True
    phases = cycles.phases_of(node.cycle) if not node.is_file else {}
    if node.phase in phases:
        return True
    close = difflib.get_close_matches(node.phase, list(phases), n=1, cutoff=0.5)
    c.error(node.span, f"the cycle '{node.cycle}' has no phase '{node.phase}'",
            f"did you mean '{close[0]}'?" if close else
            ("its phases: " + ", ".join(phases) if phases else "this cycle has no named phases"))
    return False


def shift_manoeuvre(c: Context, node: m.ShiftManoeuvre) -> None:
    """`shift from A to B at V|N rpm pedal P`: the gears, the engine speeds in both gears, the start
    speed (given, or from the engine speed in gear A, DRV-4) within the bench's limit."""
    at = node.speed
    by_rpm = at.dimension == "rotational_speed"
    start = None if by_rpm else at
    if not by_rpm and at.dimension != "speed":
        c.error(at.span, f"the shift point must be a speed (km/h, mph, m/s) or an engine speed (rpm), got "
                         f"{at.text} ({a(at.dimension)})")
        start = None
    if c.needs_driver(node, "a shift manoeuvre"):
        if c.car.powertrain.type == "electric":
            c.error(node.span, "an electric drive with a single ratio has no gears to shift")
        else:
            start = _shift_gears(c, node, start)
    if start is not None:
        c.speed_ok(start, "the start speed" if by_rpm else "the shift speed")
    if c.dim(node.pedal, "ratio", "the pedal") and not 0.0 < node.pedal.value <= 1.0:
        c.error(node.pedal.span, f"the pedal lies between 0 and 100 %, got {node.pedal.text}")
    c.timeout(node.timeout)
    c.last_speed = start  # None when it cannot be known
    c.gear = "in gear"


def _shift_gears(c: Context, node: m.ShiftManoeuvre, start: m.Quantity | None) -> m.Quantity | None:
    """Both gears exist and differ by one; the engine turns between idle and max_rpm in both at the
    start speed, which an engine speed in gear A gives (DRV-4)."""
    veh = c.car
    pt, r, at = veh.powertrain, veh.wheels.radius_m, node.speed
    missing = [g for g in (node.gear_from, node.gear_to) if not 1 <= g <= pt.gears]
    for g in missing:
        c.error(node.span, f"gear {g} does not exist: the vehicle has gears 1 to {pt.gears}")
    if abs(node.gear_from - node.gear_to) != 1:
        c.error(node.span, "a shift manoeuvre changes one gear up or down")
        return start
    if missing or pt.engine is None or at.dimension not in ("speed", "rotational_speed"):
        return start
    idle, top = pt.engine.idle_rpm, pt.engine.max_rpm
    gears = (node.gear_from, node.gear_to)
    if at.dimension == "rotational_speed":
        if not idle <= at.value <= top:
            c.error(at.span, f"the engine cannot run at {at.text}: it turns between {idle:g} and {top:g} rpm")
            return None
        v = road_speed_at(at.value, pt, node.gear_from, r)
        start = m.Quantity(v, "speed", f"{v * 3.6:.4g} km/h ({at.text} in gear {node.gear_from})", at.span)
        gears = (node.gear_to,)  # gear A turns the engine at the given speed
    for g in gears:
        rpm = engine_rpm_at(start.value, pt, g, r)
        if not idle <= rpm <= top:
            c.error(at.span, f"at {start.text} in gear {g} the engine would turn at {rpm:.0f} rpm, "
                             f"outside {idle:g}..{top:g} rpm")
    return start
