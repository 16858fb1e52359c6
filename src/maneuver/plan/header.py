"""The header of a sequence (or the command line, which wins): the control and physics steps, the
recording rate, the vehicle, the bench and a saved calibration.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.errors import ConfigFileError, PluginNotFound, SourceError, SourceErrors, Span, read_user_file
from maneuver.model import sequence as m
from maneuver.model.benches import LAYOUTS, bench_kind
from maneuver.model.constants import DEFAULT_BENCH, DEFAULT_RECORD_HZ, DEFAULT_TIMESTEP_S, default_physics_step
from maneuver.params.bench import Bench as BenchParams
from maneuver.params.bench import load_bench, resolve_bench
from maneuver.params.lab import load_limits, tighten
from maneuver.params.tomlfile import locate
from maneuver.params.vehicle import ROTATING_SHARE_ESTIMATE, Vehicle, load_vehicle
from maneuver.plan.context import Context
from maneuver.plan.files import (OutsideRoots, Roots, gate, is_file, missing_hint, not_a_file, owns_real_bench,
                                 shown, wrong_kind)
from maneuver.procedures import calibration as calibration_file
from maneuver.sim.roadload import Coefficients

_HEADER = Span(1, 1, 1)  # where an error about the command line, or a line the header lacks, points


def _step_setting(c: Context, q: m.Quantity | None, override: float | None, default: float, what: str) -> float:
    """A step from the file or the command line (which wins), between 0.1 ms and 100 ms."""
    value = default
    if q is not None and c.dim(q, "time", f"the {what}"):
        if not 1e-4 <= q.value <= 0.1:
            c.error(q.span, f"the {what} must lie between 0.1 ms and 100 ms, got {q.text}")
        else:
            value = q.value
    if override is not None:
        if not 1e-4 <= override <= 0.1:
            c.error(_HEADER, f"the {what} must lie between 0.1 ms and 100 ms, got {override * 1e3:g} ms "
                             "(from the command line)")
        else:
            value = override
    return value


def steps(c: Context, timestep_s: float | None, physics_step_s: float | None) -> tuple[float, float, float]:
    """-> the control step, the physics step of the plant (a whole fraction of it), the recording rate."""
    seq = c.seq
    dt = _step_setting(c, seq.timestep, timestep_s, DEFAULT_TIMESTEP_S, "timestep")
    c.dt = dt
    h = _step_setting(c, seq.physics_step, physics_step_s, default_physics_step(dt), "physics step")
    if h > dt + 1e-12 or abs(dt / h - round(dt / h)) > 1e-6:
        span = seq.physics_step.span if (seq.physics_step is not None and physics_step_s is None) else _HEADER
        c.error(span, f"the physics step ({h * 1e3:g} ms) must divide the timestep ({dt * 1e3:g} ms) a whole "
                      "number of times")
        h = dt
    record_hz = DEFAULT_RECORD_HZ
    if seq.record_rate is not None and c.dim(seq.record_rate, "frequency", "the recording rate"):
        if not 0.0 < seq.record_rate.value <= 1.0 / dt + 1e-9:
            c.error(seq.record_rate.span, f"the recording rate must lie in (0, {1.0 / dt:g} Hz], "
                                          f"the control rate; got {seq.record_rate.text}")
        else:
            record_hz = seq.record_rate.value
    return dt, h, record_hz


def vehicle(c: Context, override: str | Path | None) -> tuple[Vehicle | None, str | None]:
    """-> the vehicle and its path: the command line's, the header's, or none ('vehicle none')."""
    seq = c.seq
    path = None
    if override is not None:
        path = str(override)
    elif seq.vehicle is not None and seq.vehicle.value is None:
        c.unloaded = True  # 'vehicle none'
    elif seq.vehicle is not None:
        found = c.input_file(seq.vehicle.value, seq.vehicle.span, "vehicle file")
        if found is None:
            return None, str(c.base / seq.vehicle.value)
        path = str(found)
    else:
        c.error(_HEADER, "the sequence names no vehicle",
                'add a line such as: vehicle "../vehicles/sedan_1600.toml", or pass --vehicle FILE')
    if path is None:
        return None, None
    veh = c.collect(load_vehicle, path)
    rotating_mass(c, veh, path)
    return veh, path


def rotating_mass(c: Context, veh: Vehicle | None, path: str | Path | None) -> None:
    """MASS-1: a rotating mass the file gives is never below the rotating parts it models (what turns
    with the wheels in neutral); refused at its line of the vehicle file, with the figures."""
    if veh is None or path is None or veh.mass.rotating_mass_kg is None:
        return
    parts = veh.rotating_parts_kg()
    total = sum(parts.values())
    given = veh.mass.rotating_mass_kg
    if given >= total - 1e-9:
        return
    try:
        text = read_user_file(path, "vehicle")
    except SourceError as e:
        c.errors.append(e)
        return
    detail = ", ".join(f"{name} {kg:.1f} kg" for name, kg in parts.items())
    if "non-driven axle" in parts and veh.wheels.non_driven_axle_inertia_kg_m2 is None:
        detail += " (as the driven axle: the file gives no non_driven_axle_inertia_kg_m2)"
    estimate = ROTATING_SHARE_ESTIMATE * veh.mass.test_mass_kg
    c.errors.append(ConfigFileError(
        str(path), locate(text, ("mass", "rotating_mass_kg")),
        f"mass.rotating_mass_kg = {given:g} kg is below the rotating parts the file models, {total:.1f} kg "
        f"at the tyre: {detail}",
        f"give at least {total:.1f} kg, or leave it out: the rotating mass is then the larger of 3 % of the test "
        f"mass ({estimate:.1f} kg) and these parts", source=text))


def bench(c: Context, override: str | None) -> tuple[BenchParams | None, str]:
    """-> the bench file (by name or path) and the reference as given; its kind must offer its layout.
    The command line names any bench; a sequence only the lab's (plan/files.py Roots.benches), and a
    real-time one only if the lab lists it. The lab's limits file tightens the bench's limits."""
    seq = c.seq
    ref = override or (seq.bench.value if seq.bench is not None else DEFAULT_BENCH)
    params: BenchParams | None = None
    try:
        params = _bench_file(c, ref, override is not None)
    except (PluginNotFound, OutsideRoots) as e:
        c.error(seq.bench.span if (seq.bench is not None and not override) else _HEADER, str(e))
    except SourceErrors as e:
        c.errors.extend(e.errors)
    except SourceError as e:
        c.errors.append(e)
    if params is not None and c.lab.limits is not None:
        c.lab_limits = limits = c.collect(load_limits, c.lab.limits)
        params = tighten(params, limits) if limits is not None else None
    if params is not None:
        c.bench, c.bench_name = params, params.name
        c.layout_name, c.layout = params.layout, LAYOUTS.get(params.layout)
    return params, ref


def _bench_file(c: Context, ref: str, overridden: bool) -> BenchParams:
    """The bench `ref` names, if the one who names it may (raises what is wrong)."""
    path = resolve_bench(ref, None if overridden else c.base, c.lab.benches)
    if not overridden:  # a path as the sequence writes it, a name as the file it names
        named = path == c.base / ref
        path = gate(ref if named else path, c.base if named else Path(), Roots.benches(c.lab.benches), "bench file")
    problem = not_a_file(path)
    if problem is not None:
        raise PluginNotFound(f"bench file not found: {shown(path)}" if problem == "not found"
                             else wrong_kind("bench file", path, problem))
    params = load_bench(path)
    kind = bench_kind(params.kind)  # an unknown kind: PluginNotFound, reported at the bench line
    c.capabilities = kind.capabilities
    if params.layout not in kind.layouts:
        raise PluginNotFound(f"the {params.kind} bench has no layout '{params.layout}'; "
                             f"it offers: {', '.join(sorted(kind.layouts))}")
    if kind.real_time and not overridden and not owns_real_bench(c.lab, ref, path):
        raise PluginNotFound(f"'{ref}' is a real bench ({params.kind}): it is used only when the command line "
                             f"names it (--bench {ref}) or the lab's configuration lists it (real_benches)")
    return params


def calibration(c: Context, override: str | Path | None) -> tuple[Coefficients | None, str | None]:
    """-> a saved parasitic-loss calibration of this bench (replacing the bench file's), and its name
    as written."""
    seq = c.seq
    name = str(override) if override is not None else (seq.calibration.value if seq.calibration is not None else None)
    if name is None or c.bench is None:
        return None, name
    if override is None:
        path = c.input_file(seq.calibration.value, seq.calibration.span, "calibration file")
        if path is None:
            return None, name
    else:
        path = Path(override)
        if not is_file(path):
            c.error(_HEADER, f"calibration file not found: {shown(path)} (from the command line)",
                    missing_hint(path, "on the command line, paths are relative to the current folder; a "
                                       "calibration run writes calibration.toml"))
            return None, name
    return c.collect(calibration_file.load, path, c.bench.name), name
