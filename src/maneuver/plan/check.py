"""Check everything before anything moves: resolve the vehicle and the bench, and validate every
statement's units, ranges and meaning. Returns a Plan, or raises every error found at once.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.dsl.parser import parse_file
from maneuver.errors import SourceErrors
from maneuver.model import sequence as m
from maneuver.params.lab import Lab
from maneuver.plan import header, rig, study
from maneuver.plan.context import Context
from maneuver.plan.plan import Plan
from maneuver.plan.rules import check_body
from maneuver.plan.rules.criteria import check_criterion, step_facts


def check_sequence(path: str | Path, vehicle: str | Path | None = None, bench: str | None = None,
                   timestep_s: float | None = None, seed: int | None = None,
                   physics_step_s: float | None = None, calibration: str | Path | None = None,
                   variation: dict[str, float] | None = None, lab: Lab | None = None) -> Plan:
    """Parse and check a sequence file; overrides come from the command line (or a batch), and are
    trusted: they are the operator's. `lab`: the lab's allowed folders, benches and limits
    (params/lab.py); without it, only the sequence's project folder and the shipped data."""
    seq = parse_file(path)
    return check_model(seq, vehicle, bench, timestep_s, seed, physics_step_s, calibration, variation, lab)


def check_model(seq: m.Sequence, vehicle_override: str | Path | None = None, bench_override: str | None = None,
                timestep_s: float | None = None, seed: int | None = None,
                physics_step_s: float | None = None, calibration_override: str | Path | None = None,
                variation: dict[str, float] | None = None, lab: Lab | None = None) -> Plan:
    """`variation`: vehicle parameters (table.key -> value) of one run of a study; without it, a
    study's own parameter sets are all checked."""
    c = Context(seq, lab)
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
    for name, car in c.cars.items():  # the cars 'change car' puts on the rollers
        header.rotating_mass(c, car, c.base / name)
    for mon in seq.monitors:
        c.condition(mon.condition)

    if c.errors:
        raise SourceErrors(c.errors)
    assert (c.vehicle is not None or c.unloaded) and bench is not None
    return Plan(seq, c.vehicle, vehicle_path or "none", bench, bench_ref, dt, record_hz,
                seed if seed is not None else (seq.seed if seq.seed is not None else 0), h,
                seq.road_load.value if seq.road_load is not None else "coefficients",
                control, cal, dict(c.cars), cal_name if cal is not None else None, checked=True,
                variation=dict(variation or {}))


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
