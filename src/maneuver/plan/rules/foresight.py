"""What cannot pass, seen before the run: a set point a `stop` monitor forbids, a timeout shorter
than what its statements take at the least, a drive cycle that asks more power than the car has
(docs/language.md, "Foresight"). Each error stands at the statement (or the timeout) with a note at what forbids it.
"""

from __future__ import annotations

from dataclasses import dataclass

from maneuver import cycles
from maneuver.errors import SourceError, SourceNote, Span, located
from maneuver.model import sequence as m
from maneuver.plan.context import Context

_EPS = 1e-9
REACHED_MPS = 0.2 / 3.6  # a speed counts as reached within 0.2 km/h (docs/language.md, "Actions")


@dataclass(frozen=True)
class Ceiling:
    """A speed a `stop` monitor does not let the car reach: `speed < 140 km/h` (strict) or `<=`."""

    speed: m.Quantity
    strict: bool
    span: Span  # the monitor's condition

    def forbids(self, v: float) -> bool:
        return v >= self.speed.value - _EPS if self.strict else v > self.speed.value + _EPS


def _terms(cond):
    """The comparisons a condition requires all of (an `or` requires none of its own)."""
    if isinstance(cond, m.AllOf):
        for t in cond.terms:
            yield from _terms(t)
    elif isinstance(cond, (m.Compare, m.Between)):
        yield cond


def ceilings(seq: m.Sequence) -> list[Ceiling]:
    out = []
    for mon in seq.monitors:
        if mon.reaction != "stop":
            continue
        for t in _terms(mon.condition):
            sig = t.signal
            if sig.name != "speed" or sig.op is not None or sig.absolute:
                continue
            if isinstance(t, m.Compare) and t.op in ("<", "<=") and t.value.dimension == "speed":
                out.append(Ceiling(t.value, t.op == "<", t.span))
            elif isinstance(t, m.Between) and t.high.dimension == "speed":
                out.append(Ceiling(t.high, False, t.span))
    return out


def _targets(node) -> list[tuple[float, str, Span]]:
    """The speeds a statement certainly brings the car to: (m/s, as written, where)."""
    if isinstance(node, (m.Accelerate, m.Hold)) and node.until is None and node.speed.dimension == "speed":
        return [(node.speed.value, node.speed.text, node.speed.span)]
    if isinstance(node, m.Coastdown) and node.v_start.dimension == "speed":
        return [(node.v_start.value, f"{node.v_start.text} (a coastdown starts above V1)", node.v_start.span)]
    if isinstance(node, m.ShiftManoeuvre) and node.speed.dimension == "speed":
        return [(node.speed.value, node.speed.text, node.speed.span)]
    if isinstance(node, m.DriveCycle) and not node.is_file and node.cycle in cycles.SHIPPED:
        top = cycles.shipped(node.cycle).max_kmh
        return [(top / 3.6, f"{top:.1f} km/h (the top of {node.cycle})", node.cycle_span)]
    return []


def _error(c: Context, span: Span, message: str, hint: str | None, note: SourceNote) -> None:
    err: SourceError = located(span, c.seq.path, c.seq.source, message, hint)
    err.notes = err.notes + (note,)
    c.errors.append(err)


def monitor_limits(c: Context) -> None:
    """A statement that brings the car to a speed a `stop` monitor forbids would abort the run."""
    limits = ceilings(c.seq)
    if not limits:
        return
    for step in c.seq.steps:
        for node in m.actions(step.body):
            for v, text, span in _targets(node):
                hit = next((lim for lim in limits if lim.forbids(v)), None)
                if hit is None:
                    continue
                op = "<" if hit.strict else "<="
                note = SourceNote(c.seq.path, hit.span, f"the monitor that stops the run: speed {op} {hit.speed.text}",
                                  source=c.seq.source)
                _error(c, span, f"{text} cannot pass: a monitor stops the run at {hit.speed.text}",
                       "lower the set point, or the monitor's limit", note)


# ---- timeouts -------------------------------------------------------------------------------------
def _least(c: Context, node, speed: list[float]) -> float:
    """The least time a statement takes (0 when it cannot be known); `speed`: the speed before it,
    known for accelerate and hold (updated in place)."""
    if isinstance(node, (m.Repeat, m.RepeatUntil)):
        once = sum(_least(c, n, speed) for n in node.body)
        return once * (node.count if isinstance(node, m.Repeat) and isinstance(node.count, int) else 1)
    if isinstance(node, m.Wait) and node.duration.dimension == "time":
        return max(0.0, node.duration.value)
    if isinstance(node, (m.Accelerate, m.Hold)) and node.until is None and node.speed.dimension == "speed":
        return _set_point(c, node, speed)
    if isinstance(node, m.DriveCycle) and not node.is_file and node.cycle in cycles.SHIPPED and node.phase is None:
        speed[0] = float("nan")
        return cycles.shipped(node.cycle).duration_s * max(1, node.repeat)
    speed[0] = float("nan")  # what the car does after anything else is known only at run time
    return 0.0


def _set_point(c: Context, node: m.Accelerate | m.Hold, speed: list[float]) -> float:
    """The ramp from the speed before (0 when not known: max(0, NaN) is 0) and the time held."""
    rate = node.rate.value if isinstance(node, m.Accelerate) and node.rate is not None \
        and node.rate.dimension == "acceleration" and node.rate.value > 0 else _motoring(c)
    ramp = max(0.0, abs(node.speed.value - speed[0]) - REACHED_MPS) / rate if rate else 0.0
    speed[0] = node.speed.value
    held = node.duration.value if isinstance(node, m.Hold) and node.duration.dimension == "time" else 0.0
    return ramp + max(0.0, held)


def _motoring(c: Context) -> float | None:
    """The ramp of a set point without its own rate, motored or driven (0: not known)."""
    return c.bench.machine.motoring_accel_mps2 if c.bench is not None else None


def timeouts(c: Context) -> None:
    """A timeout shorter than the least its statements take ends the step in a failure, certainly."""
    speed = [0.0]  # the rollers stand still at the start of the run
    for step in c.seq.steps:
        total = 0.0
        longest: tuple[float, object] | None = None
        for node in step.body:
            least = _least(c, node, speed)
            if least != least:  # NaN: from a speed not known
                least = 0.0
            total += least
            if longest is None or least > longest[0]:
                longest = (least, node)
            own = getattr(node, "timeout", None)
            if own is not None and own.dimension == "time" and 0.0 < own.value < least - _EPS:
                note = SourceNote(c.seq.path, node.span, f"this statement takes at least {least:.1f} s",
                                  source=c.seq.source)
                _error(c, own.span, f"a timeout of {own.text} is shorter than the {least:.1f} s the statement takes "
                                    "at the least", "give it a longer timeout, or none (each has a default)", note)
        t = step.timeout
        if t is not None and t.dimension == "time" and 0.0 < t.value < total - _EPS and longest is not None:
            note = SourceNote(c.seq.path, longest[1].span, f"the longest of them, at least {longest[0]:.1f} s",
                              source=c.seq.source)
            _error(c, t.span, f"the step's timeout of {t.text} is shorter than the {total:.1f} s its statements take "
                              "at the least", "give the step a longer timeout", note)


# ---- a drive cycle's power ------------------------------------------------------------------------
def peak_power_W(veh, trace) -> tuple[float, float, float, float]:
    """FS-1 (docs/physics.md): the most power the trace asks at the wheels, (F_RL(v) + m_eff a) v,
    with a by central differences; -> (watts, time s, speed m/s, acceleration m/s^2)."""
    import numpy as np  # here, not at the checker's start-up: only a sequence that drives a cycle needs it

    v = np.asarray(trace.speed_mps, dtype=float)
    t = np.asarray(trace.time_s, dtype=float)
    acc = np.gradient(v, t)
    road = veh.road_load.coefficients()
    kmh = v * 3.6
    power = (road.f0_N + road.f1_N_per_kmh * kmh + road.f2_N_per_kmh2 * kmh * kmh + veh.effective_mass_kg * acc) * v
    k = int(np.argmax(power))
    return float(power[k]), float(t[k]), float(v[k]), float(acc[k])


def rated_power_W(veh) -> float | None:
    """FS-1: the most the powertrain gives: the full-load curve's largest T(n) 2 pi n / 60 (up to
    max_rpm), or an electric motor's motor_power_kW; None without a powertrain."""
    pt = veh.powertrain
    if pt is None:
        return None
    if pt.type == "electric":
        return pt.motor_power_kW * 1e3 if pt.motor_power_kW else None
    import numpy as np

    e = pt.engine
    n = np.linspace(e.full_load_rpm[0], min(e.full_load_rpm[-1], e.max_rpm), 400)
    return float(np.max(np.interp(n, e.full_load_rpm, e.full_load_Nm) * n * 2.0 * np.pi / 60.0))


def cycle_power(c: Context) -> None:
    """A shipped drive cycle that asks more power at the wheels than the car's powertrain gives at
    all cannot be followed."""
    for step in c.seq.steps:
        veh = c.step_car.get(step.name)
        rated = rated_power_W(veh) if veh is not None else None
        if rated is None:
            continue
        for node in m.actions(step.body):
            if not (isinstance(node, m.DriveCycle) and not node.is_file and node.cycle in cycles.SHIPPED):
                continue
            need, t, v, acc = peak_power_W(veh, cycles.shipped(node.cycle))
            if need <= rated:
                continue
            span = c.seq.vehicle.span if c.seq.vehicle is not None else Span(1, 1, 1)
            note = SourceNote(c.seq.path, span, f"the vehicle '{veh.name}': {rated / 1e3:.0f} kW at most",
                              source=c.seq.source)
            _error(c, node.cycle_span, f"{node.cycle} asks {need / 1e3:.0f} kW at the wheels at {t:.0f} s "
                                       f"({v * 3.6:.0f} km/h, {acc:.2f} m/s^2), more than the "
                                       f"{rated / 1e3:.0f} kW the car's powertrain gives",
                   "drive a cycle the car can follow, or a car that can follow it", note)
