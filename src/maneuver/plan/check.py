"""Check everything before anything moves: resolve the vehicle and the bench, and validate every
statement's units, ranges and meaning. Returns a Plan, or raises every error found at once.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.dsl.parser import read_source
from maneuver.dsl.recover import Parsed, parse_all
from maneuver.errors import SourceError, SourceErrors
from maneuver.model import sequence as m
from maneuver.params.lab import Lab
from maneuver.plan.files import Roots
from maneuver.plan import header, library, parameters, rig, study
from maneuver.plan import variation as variation_m
from maneuver.plan.context import Context
from maneuver.plan.plan import Plan
from maneuver.plan.rules import check_body
from maneuver.plan.rules import foresight
from maneuver.plan.rules.criteria import check_criterion, step_facts


def check_sequence(path: str | Path, vehicle: str | Path | None = None, bench: str | None = None,
                   timestep_s: float | None = None, seed: int | None = None,
                   physics_step_s: float | None = None, calibration: str | Path | None = None,
                   variation: dict[str, float] | None = None, params: dict[str, str] | None = None,
                   lab: Lab | None = None) -> Plan | None:
    """Parse and check a sequence file; overrides come from the command line (or a batch), and are
    trusted: they are the operator's. `params`: the parameters' values as written after --set. `lab`:
    the lab's allowed folders, benches and limits (params/lab.py); without it, only the sequence's
    project folder and the shipped data."""
    return check_source(read_source(path), path, vehicle, bench, timestep_s, seed, physics_step_s, calibration,
                        variation, params=params, lab=lab)


def check_source(text: str, path: str | Path, *overrides, **named) -> Plan | None:
    """Parse and check a sequence's text (check_model's overrides after it). Raises every error of
    the text at once: the syntax errors, and the checker's errors in the blocks they leave intact.
    None for a file of procedures only (a library a sequence uses), which cannot run by itself."""
    parsed = parse_all(text, path)
    if not parsed.errors and library.holds_procedures_only(parsed.sequence):
        # its `use` lines; its procedures are checked at each call
        _, errors = library.expand(parsed.sequence, _roots(parsed.sequence, named.get("lab")))
        if errors:
            raise SourceErrors(in_order(errors, str(path)))
        return None
    if not parsed.errors:
        try:
            return check_model(parsed.sequence, *overrides, **named)
        except SourceErrors as e:
            raise SourceErrors(in_order(e.errors, str(path))) from None
    errors = list(parsed.errors)
    if parsed.sequence is not None:
        try:
            check_model(parsed.sequence, *overrides, **named)
        except SourceErrors as e:
            errors += independent(e.errors, parsed, text, str(path))
    raise SourceErrors(in_order(errors, str(path)))


def independent(errors: list[SourceError], parsed: Parsed, text: str, path: str) -> list[SourceError]:
    """The checker's errors but those after a line in error in its top-level block (a header line,
    a step, a monitor block): what the checker says there may be the echo of the line's stand-in."""
    starts = [n for n, row in enumerate(text.split("\n"), 1) if row[:1] not in ("", " ", "\t", "#")]

    def block(line: int) -> int:
        return max((s for s in starts if s <= line), default=0)

    first: dict[int, int] = {}  # a block -> its first line in error
    for h in sorted(parsed.holes):
        first.setdefault(block(h), h)
    return [e for e in errors if e.path != path or e.span.line < first.get(block(e.span.line), e.span.line + 1)]


def in_order(errors: list[SourceError], path: str) -> list[SourceError]:
    """The sequence's errors by position; an error in a used file at its call (its note in the
    sequence), after the sequence's own there; errors in other files last, as found."""
    def key(e: SourceError):
        if e.path == path:
            return (0, e.span.line, e.span.column, 0)
        at = next((n.span for n in e.notes if n.path == path), None)
        return (0, at.line, at.column, 1) if at is not None else (1, 0, 0, 0)
    return sorted(errors, key=key)


def _roots(seq: m.Sequence, lab: Lab | None) -> Roots:
    """Where the files a sequence uses may lie (plan/files.py)."""
    return Roots.of(seq.path, (lab or Lab()).allow)


def check_model(seq: m.Sequence, vehicle_override: str | Path | None = None, bench_override: str | None = None,
                timestep_s: float | None = None, seed: int | None = None,
                physics_step_s: float | None = None, calibration_override: str | Path | None = None,
                variation: dict[str, float] | None = None, params: dict[str, str] | None = None,
                lab: Lab | None = None) -> Plan:
    """`variation`: vehicle parameters (table.key -> value) and the sequence's own parameters (name
    -> value in its default's unit) of one run of a study; without it, a study's own parameter sets
    are all checked. `params`: the parameters' values from the command line (`--set`), as written.
    `lab`: the lab's folders, benches and limits (params/lab.py)."""
    names = frozenset(p.name for p in seq.params)
    written = seq
    seq, use_errors = library.expand(seq, _roots(seq, lab))
    seq, bind_errors = parameters.bind(seq, params, {k: v for k, v in (variation or {}).items() if k in names})
    c = Context(seq, lab)
    c.errors.extend(use_errors + bind_errors)
    dt, h, record_hz = header.steps(c, timestep_s, physics_step_s)
    veh, vehicle_path = header.vehicle(c, vehicle_override)
    c.vehicle = c.car = study.varied_vehicle(c, veh, variation)
    bench, bench_ref = header.bench(c, bench_override)
    rig.controller_stability(c, h, overridden=timestep_s is not None or physics_step_s is not None)
    c.physical = seq.road_load is not None and seq.road_load.value == "physical"
    if not c.physical:
        study.refuse_idle_parameters(c, variation)
    rig.road_load(c)
    rig.unloaded_rollers(c)
    rig.can_watchdog(c, overridden=timestep_s is not None)
    control = rig.control(c)
    cal, cal_name = header.calibration(c, calibration_override)
    _check_steps(c)
    foresight.monitor_limits(c)
    foresight.timeouts(c)
    foresight.cycle_power(c)
    for name, car in c.cars.items():  # the cars 'change car' puts on the rollers
        header.rotating_mass(c, car, c.base / name)
    for mon in seq.monitors:
        c.condition(mon.condition)

    if variation is None and seq.variations:
        c.errors += _study_extremes(written, names, (vehicle_override, bench_override, timestep_s, seed,
                                                     physics_step_s, calibration_override), params, c.errors)
    if c.errors:
        raise SourceErrors(c.errors)
    assert (c.vehicle is not None or c.unloaded) and bench is not None
    return Plan(seq, c.vehicle, vehicle_path or "none", bench, bench_ref, dt, record_hz,
                seed if seed is not None else (seq.seed if seq.seed is not None else 0), h,
                seq.road_load.value if seq.road_load is not None else "coefficients",
                control, cal, dict(c.cars), cal_name if cal is not None else None, checked=True,
                variation=dict(variation or {}))


def _study_extremes(seq: m.Sequence, names: frozenset[str], overrides: tuple, params: dict[str, str] | None,
                    found: list[SourceError]) -> list[SourceError]:
    """A study that varies the sequence's parameters is checked at each one's lowest and highest
    value too: the uses' ranges (a set point within the bench's limit) hold for every run."""
    try:
        sets = variation_m.expand(seq.variations, names)
    except variation_m.VariationError:
        return []  # reported with the study's check
    values = [{k: v for k, v in ps.values if k in names} for ps in sets]
    if not values or not values[0]:
        return []
    seen = {e.render() for e in found}
    out: list[SourceError] = []
    for pick in (min, max):
        one = {k: pick(v[k] for v in values) for k in values[0]}
        try:
            check_model(seq, *overrides, variation=one, params=params)
        except SourceErrors as e:
            out += [err for err in e.errors if err.render() not in seen and not seen.add(err.render())]
    return out


def _check_steps(c: Context) -> None:
    names: set[str] = set()
    for step in c.seq.steps:
        if step.name in names:
            c.error(step.span, f"a step named '{step.name}' already exists")
        names.add(step.name)
        c.timeout(step.timeout)
        c.coastdown_seen = False
        c.last_speed = None
        check_body(c, step.body)
        facts = step_facts(step)
        for chk in step.checks:
            check_criterion(c, chk, facts)
        c.step_car[step.name] = c.car
        c.step_coastdowns[step.name] = len(facts.coastdowns)
