"""The .mnv language: every statement parses into its model node with SI values, every unit converts,
no lark object survives into the model, and the errors users meet most read exactly as intended."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from lark import Token, Tree

from maneuver import units
from maneuver.dsl.parser import parse, parse_file
from maneuver.errors import (ConfigFileError, ManeuverError, SequenceSemanticError, SequenceSyntaxError, SourceError,
                             SourceErrors, Span)
from maneuver.model import sequence as m
from maneuver.plan import check_model, check_sequence

ROOT = Path(__file__).resolve().parent.parent
SEQUENCES = ROOT / "sequences"
VEHICLES = ROOT / "vehicles"
KMH = 1 / 3.6

# A sequence with every statement form of the grammar, comments everywhere.
ALL_STATEMENTS = """\
# leading comment
sequence "All statements"   # trailing comment
vehicle "../vehicles/compact_1l0_mt.toml"
bench single_roller_2wd
timestep 10 ms
record at 10 Hz
seed 42

# between blocks
step one timeout 20 min:
    # comment in a block
    shift to gear 3
    shift neutral
    shift to neutral
    accelerate to 130 km/h
    accelerate to 60 mph at 1.5 m/s^2 timeout 2 min
    hold 130 km/h for 30 s timeout 1 min
    coast until speed < 20 km/h and abs(accel) <= 0.5 m/s^2 or time >= 2 min timeout 5 min
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h in bands of 10 km/h fit f0 f2 timeout 10 min
    coast until speed between 10 km/h and 20 km/h
    accelerate to 100 km/h
    coastdown from 100 km/h to 20 km/h
    wait 500 ms
    repeat 2:
        wait 1 s
            # an oddly indented comment
        repeat 3:
            hold 50 km/h for 1 s
    check band_time within 5 % above 55 km/h
    check band_time within 10 % at or below 55 km/h
    check band_time within 2 % below 30 km/h
    check band_time within 3 % at or above 30 km/h
    check band_time within 7 %
    check f2 within 3 % of target
    check max speed < 135 km/h
    check min force >= -2 kN during step
    check mean accel > -1 m/s^2 at end
    check speed <= 90 km/h during last 10 s
    check abs(force) < 3 kN during first 2 s
    check speed between 70 km/h and 90 km/h
    check mean force between 100 N and 200 N during last 5 s
    check speed = 80 km/h +- 1 km/h
    check mean force = 150 N within 2 % at end

monitor:
    speed < 140 km/h else stop
    abs(force) < 5 kN else warn   # comment
    speed between 0 km/h and 150 km/h else warn
# trailing comment without a newline"""


def stmt(line: str) -> object:
    """The one model node of a single statement inside a step."""
    seq = parse(f"step s:\n    {line}\n", "t.mnv")
    (step,) = seq.steps
    (node,) = step.body + step.checks
    return node


def q(node: m.Quantity) -> tuple[float, str]:
    return node.value, node.dimension


def approx(value: float, dimension: str):
    return (pytest.approx(value, rel=1e-12, abs=1e-12), dimension)


# ---- header -------------------------------------------------------------------------------------
def test_header_lines():
    seq = parse('sequence "Road load"\nvehicle "../vehicles/sedan_1600.toml"\nbench single_roller_2wd\n'
                "timestep 5 ms\nrecord at 20 Hz\nseed 7\n", "h.mnv")
    assert seq.path == "h.mnv"
    assert seq.name == "Road load"
    assert seq.vehicle.value == "../vehicles/sedan_1600.toml"
    assert seq.vehicle.span == Span(2, 9, 29)  # the quoted path, for "file not found"
    assert seq.bench.value == "single_roller_2wd"
    assert q(seq.timestep) == approx(0.005, "time")
    assert q(seq.record_rate) == approx(20.0, "frequency")
    assert seq.seed == 7
    assert seq.steps == () and seq.monitors == ()


def test_header_is_optional_and_bench_may_be_a_quoted_path():
    seq = parse('bench "rigs/my bench.toml"\n')
    assert seq.bench.value == "rigs/my bench.toml"
    assert seq.name is None and seq.vehicle is None and seq.timestep is None and seq.record_rate is None
    assert seq.seed is None


@pytest.mark.parametrize("text", ["", "\n", "# only a comment", "# a\n\n   # b\n\n"])
def test_empty_and_comment_only_files(text):
    seq = parse(text)
    assert seq.steps == () and seq.monitors == () and seq.name is None


# ---- actions ------------------------------------------------------------------------------------
def test_accelerate():
    node = stmt("accelerate to 100 km/h")
    assert isinstance(node, m.Accelerate)
    assert q(node.speed) == approx(100 * KMH, "speed")
    assert node.speed.text == "100 km/h"
    assert node.rate is None and node.timeout is None


def test_accelerate_with_rate_and_timeout():
    node = stmt("accelerate to 60 mph at 1.5 m/s^2 timeout 2 min")
    assert q(node.speed) == approx(60 * 0.44704, "speed")
    assert q(node.rate) == approx(1.5, "acceleration")
    assert q(node.timeout) == approx(120.0, "time")
    assert node.span == Span(2, 5, 47)


def test_accelerate_with_timeout_only():
    node = stmt("accelerate to 50 km/h timeout 30 s")
    assert node.rate is None
    assert q(node.timeout) == approx(30.0, "time")


def test_hold():
    node = stmt("hold 80 km/h for 5 min")
    assert isinstance(node, m.Hold)
    assert q(node.speed) == approx(80 * KMH, "speed")
    assert q(node.duration) == approx(300.0, "time")
    assert node.timeout is None
    assert q(stmt("hold 80 km/h for 10 s timeout 1 min").timeout) == approx(60.0, "time")


@pytest.mark.parametrize("line", ["shift neutral", "shift to neutral"])
def test_shift_neutral(line):
    node = stmt(line)
    assert isinstance(node, m.ShiftNeutral)
    assert node.timeout is None


@pytest.mark.parametrize("line", ["shift to gear 3", "shift gear 3"])
def test_shift_gear(line):
    node = stmt(line)
    assert isinstance(node, m.ShiftGear)
    assert node.gear == 3 and type(node.gear) is int


@pytest.mark.parametrize("line, value", [("shift from 2 to 3 at 40 km/h pedal 60 %", approx(40 * KMH, "speed")),
                                         ("shift from 2 to 3 at 3000 rpm pedal 60 %", approx(3000.0, "rotational_speed"))])
def test_shift_manoeuvre_at_a_speed_or_an_engine_speed(line, value):
    node = stmt(line)
    assert isinstance(node, m.ShiftManoeuvre)
    assert (node.gear_from, node.gear_to) == (2, 3)
    assert q(node.speed) == value
    assert q(node.pedal) == approx(0.6, "ratio")
    assert node.timeout is None


def test_coast_until_simple_comparison():
    node = stmt("coast until speed < 20 km/h")
    assert isinstance(node, m.Coast)
    assert node.timeout is None
    cond = node.until
    assert isinstance(cond, m.Compare)
    assert cond.signal == m.SignalRef("speed", False, Span(2, 17, 5))
    assert cond.op == "<"
    assert q(cond.value) == approx(20 * KMH, "speed")


@pytest.mark.parametrize("op", ["<", "<=", ">", ">="])
def test_coast_until_every_comparison(op):
    assert stmt(f"coast until speed {op} 20 km/h").until.op == op


def test_coast_until_and_binds_tighter_than_or():
    node = stmt("coast until speed < 20 km/h and abs(accel) <= 0.5 m/s^2 or time >= 2 min timeout 5 min")
    assert q(node.timeout) == approx(300.0, "time")
    top = node.until
    assert isinstance(top, m.AnyOf) and len(top.terms) == 2
    both, late = top.terms
    assert isinstance(both, m.AllOf) and len(both.terms) == 2
    slow, calm = both.terms
    assert (slow.signal.name, slow.signal.absolute, slow.op) == ("speed", False, "<")
    assert (calm.signal.name, calm.signal.absolute, calm.op) == ("accel", True, "<=")
    assert calm.signal.label() == "abs(accel)"
    assert q(calm.value) == approx(0.5, "acceleration")
    assert (late.signal.name, late.op) == ("time", ">=")
    assert q(late.value) == approx(120.0, "time")


def test_coast_until_chains_flatten():
    node = stmt("coast until speed < 1 km/h or speed > 200 km/h or time > 1 h")
    assert isinstance(node.until, m.AnyOf) and len(node.until.terms) == 3
    node = stmt("coast until speed < 1 km/h and force < 1 N and time > 1 h")
    assert isinstance(node.until, m.AllOf) and len(node.until.terms) == 3


def test_coast_until_between_and_abs_with_spaces():
    node = stmt("coast until speed between 10 km/h and 20 km/h")
    cond = node.until
    assert isinstance(cond, m.Between)
    assert q(cond.low) == approx(10 * KMH, "speed")
    assert q(cond.high) == approx(20 * KMH, "speed")
    node = stmt("coast until abs( force ) between 1 N and 2 N and speed < 5 km/h")
    first, second = node.until.terms
    assert isinstance(first, m.Between) and first.signal.absolute and first.signal.name == "force"
    assert isinstance(second, m.Compare)


def test_coastdown_full():
    node = stmt("coastdown from 125 km/h to 15 km/h in bands of 10 km/h fit f0 f2 timeout 10 min")
    assert isinstance(node, m.Coastdown)
    assert q(node.v_start) == approx(125 * KMH, "speed")
    assert q(node.v_end) == approx(15 * KMH, "speed")
    assert q(node.band_width) == approx(10 * KMH, "speed")
    assert node.fit_terms == ("f0", "f2")
    assert q(node.timeout) == approx(600.0, "time")


def test_coastdown_defaults():
    node = stmt("coastdown from 100 km/h to 20 km/h")
    assert node.band_width is None and node.timeout is None
    assert node.fit_terms == ("f0", "f1", "f2")
    assert stmt("coastdown from 100 km/h to 20 km/h fit f0 f1 f2").fit_terms == ("f0", "f1", "f2")
    assert q(stmt("coastdown from 100 km/h to 20 km/h timeout 3 min").timeout) == approx(180.0, "time")


def test_wait():
    node = stmt("wait 500 ms")
    assert isinstance(node, m.Wait)
    assert q(node.duration) == approx(0.5, "time")


def test_repeat_nests():
    seq = parse("step s:\n    repeat 2:\n        wait 1 s\n        repeat 3:\n            hold 50 km/h for 1 s\n"
                "    wait 2 s\n")
    (outer, after) = seq.steps[0].body
    assert isinstance(outer, m.Repeat) and outer.count == 2
    wait, inner = outer.body
    assert isinstance(wait, m.Wait)
    assert isinstance(inner, m.Repeat) and inner.count == 3
    assert isinstance(inner.body[0], m.Hold)
    assert isinstance(after, m.Wait) and q(after.duration) == approx(2.0, "time")


def test_step_name_timeout_and_body_checks_split():
    seq = parse("step warm_up timeout 20 min:\n    hold 80 km/h for 1 s\n    check max speed < 90 km/h\n"
                "    wait 1 s\n\nstep second:\n    wait 2 s\n")
    first, second = seq.steps
    assert first.name == "warm_up"
    assert q(first.timeout) == approx(1200.0, "time")
    assert [type(n) for n in first.body] == [m.Hold, m.Wait]
    assert [type(n) for n in first.checks] == [m.SignalCheck]
    assert second.name == "second" and second.timeout is None and second.checks == ()


# ---- criteria -----------------------------------------------------------------------------------
@pytest.mark.parametrize("tail, op, kmh", [
    ("above 55 km/h", "above", 55),
    ("at or below 55 km/h", "at or below", 55),
    ("below 30 km/h", "below", 30),
    ("at or above 30 km/h", "at or above", 30),
])
def test_check_band_time_with_range(tail, op, kmh):
    node = stmt(f"check band_time within 5 % {tail}")
    assert isinstance(node, m.BandTimeCheck)
    assert q(node.tolerance) == approx(0.05, "ratio")
    assert node.band_range.op == op
    assert q(node.band_range.speed) == approx(kmh * KMH, "speed")


def test_check_band_time_without_range():
    node = stmt("check band_time within 10 %")
    assert q(node.tolerance) == approx(0.10, "ratio")
    assert node.band_range is None


@pytest.mark.parametrize("coef", ["f0", "f1", "f2"])
def test_check_coefficient_of_target(coef):
    node = stmt(f"check {coef} within 3 % of target")
    assert isinstance(node, m.CoefCheck)
    assert node.coef == coef
    assert q(node.tolerance) == approx(0.03, "ratio")


@pytest.mark.parametrize("agg", [None, "max", "min", "mean"])
@pytest.mark.parametrize("op", ["<", "<=", ">", ">="])
def test_check_compare_aggregates_and_operators(agg, op):
    prefix = f"{agg} " if agg else ""
    node = stmt(f"check {prefix}speed {op} 135 km/h")
    assert isinstance(node, m.SignalCheck)
    assert (node.agg, node.kind, node.op) == (agg, "compare", op)
    assert node.signal.name == "speed" and not node.signal.absolute
    assert q(node.value) == approx(135 * KMH, "speed")
    assert node.high is None and node.tol is None and node.tol_relative is False
    assert node.window == m.Window("step")  # the default window


@pytest.mark.parametrize("tail, kind, seconds", [
    ("during step", "step", None),
    ("at end", "end", None),
    ("during last 10 s", "last", 10.0),
    ("during first 2 min", "first", 120.0),
])
def test_check_windows(tail, kind, seconds):
    node = stmt(f"check mean force >= -2 kN {tail}")
    assert q(node.value) == approx(-2000.0, "force")
    assert node.window.kind == kind
    if seconds is None:
        assert node.window.duration is None
    else:
        assert q(node.window.duration) == approx(seconds, "time")


def test_check_abs_signal():
    node = stmt("check abs(force) < 3 kN during first 2 s")
    assert node.signal.absolute and node.signal.name == "force"
    assert q(node.value) == approx(3000.0, "force")


def test_check_between():
    node = stmt("check speed between 70 km/h and 90 km/h")
    assert (node.agg, node.kind, node.op) == (None, "between", None)
    assert q(node.value) == approx(70 * KMH, "speed")
    assert q(node.high) == approx(90 * KMH, "speed")
    node = stmt("check mean force between 100 N and 200 N during last 5 s")
    assert node.agg == "mean" and node.window.kind == "last"


def test_check_equal_absolute_tolerance():
    node = stmt("check speed = 80 km/h +- 1 km/h")
    assert (node.kind, node.tol_relative) == ("equal", False)
    assert q(node.value) == approx(80 * KMH, "speed")
    assert q(node.tol) == approx(1 * KMH, "speed")
    assert node.window == m.Window("step")


def test_check_equal_relative_tolerance():
    node = stmt("check mean force = 150 N within 2 % at end")
    assert (node.agg, node.kind, node.tol_relative) == ("mean", "equal", True)
    assert q(node.value) == approx(150.0, "force")
    assert q(node.tol) == approx(0.02, "ratio")
    assert node.window == m.Window("end")


def test_check_equal_with_window():
    node = stmt("check speed = 80 km/h +- 1 km/h during last 60 s")
    assert node.window.kind == "last" and q(node.window.duration) == approx(60.0, "time")


# ---- monitors -----------------------------------------------------------------------------------
def test_monitor_block():
    seq = parse("monitor:\n    speed < 140 km/h else stop\n    abs(force) < 5 kN else warn\n"
                "    speed between 0 km/h and 150 km/h and force > -9 kN else warn\n")
    a, b, c = seq.monitors
    assert (a.reaction, b.reaction, c.reaction) == ("stop", "warn", "warn")
    assert isinstance(a.condition, m.Compare) and q(a.condition.value) == approx(140 * KMH, "speed")
    assert b.condition.signal.absolute and q(b.condition.value) == approx(5000.0, "force")
    assert isinstance(c.condition, m.AllOf) and isinstance(c.condition.terms[0], m.Between)
    assert a.span.line == 2 and c.span.line == 4


def test_several_monitor_blocks_are_joined():
    seq = parse("monitor:\n    speed < 140 km/h else stop\nstep s:\n    wait 1 s\n"
                "monitor:\n    force < 9 kN else warn\n")
    assert [mon.reaction for mon in seq.monitors] == ["stop", "warn"]
    assert len(seq.steps) == 1


# ---- layout -------------------------------------------------------------------------------------
def test_comments_anywhere_and_the_whole_language():
    seq = parse(ALL_STATEMENTS, SEQUENCES / "all.mnv")
    assert seq.name == "All statements" and seq.seed == 42
    (step,) = seq.steps
    assert len(step.body) == 14 and len(step.checks) == 15
    assert len(seq.monitors) == 3
    # and it means something possible: the checker accepts it with the vehicle it names
    plan = check_model(seq)
    assert plan.vehicle.gears == 5
    assert plan.timestep_s == pytest.approx(0.01) and plan.record_hz == pytest.approx(10.0) and plan.seed == 42


def test_crlf_tabs_and_line_continuation():
    lf = "step a:\n    wait 1 s\n    hold 80 km/h for 10 s\n"
    crlf = parse(lf.replace("\n", "\r\n")).steps[0]
    plain = parse(lf).steps[0]
    assert [q(n.duration) for n in crlf.body] == [q(n.duration) for n in plain.body]
    tabs = parse("step a:\n\twait 1 s\n\trepeat 2:\n\t\twait 2 s\n").steps[0]
    assert isinstance(tabs.body[1], m.Repeat)
    cont = parse("step a:\n    hold 80 km/h \\\n        for 10 s\n").steps[0].body[0]
    assert q(cont.duration) == approx(10.0, "time")


def test_numbers():
    assert stmt("wait 1.5 s").duration.value == 1.5
    assert stmt("wait .5 s").duration.value == 0.5
    assert stmt("wait 5. s").duration.value == 5.0
    assert stmt("wait 1e2 ms").duration.value == pytest.approx(0.1)
    assert stmt("wait 2E-3 h").duration.value == pytest.approx(7.2)
    assert stmt("check force > -1.5e3 N").value.value == -1500.0


def test_sample_sequence_parses():
    seq = parse_file(SEQUENCES / "coastdown.mnv")
    assert seq.name == "Coastdown 125 -> 15 km/h"
    assert [s.name for s in seq.steps] == ["warm_up", "coastdowns"]
    repeat = seq.steps[1].body[0]
    assert isinstance(repeat, m.Repeat) and repeat.count == 3
    assert isinstance(repeat.body[2], m.Coastdown)
    assert q(repeat.body[2].band_width) == approx(10 * KMH, "speed")
    assert len(seq.monitors) == 2
    plan = check_sequence(SEQUENCES / "coastdown.mnv")
    assert plan.vehicle_path.endswith("sedan_1600.toml")


# ---- no lark objects in the model ---------------------------------------------------------------
def _walk(obj, where="seq"):
    yield where, obj
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            yield from _walk(getattr(obj, f.name), f"{where}.{f.name}")
    elif isinstance(obj, (tuple, list)):
        for i, item in enumerate(obj):
            yield from _walk(item, f"{where}[{i}]")
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk(k, f"{where}<key>")
            yield from _walk(v, f"{where}[{k!r}]")


SHIPPED_SEQUENCES = sorted(str(p.relative_to(SEQUENCES)) for p in SEQUENCES.rglob("*.mnv"))


@pytest.mark.parametrize("path", ["all"] + SHIPPED_SEQUENCES)
def test_no_lark_tree_or_token_survives(path):
    seq = parse(ALL_STATEMENTS) if path == "all" else parse_file(SEQUENCES / path)
    seen = 0
    for where, obj in _walk(seq):
        seen += 1
        assert not isinstance(obj, (Tree, Token)), f"{where} is a lark {type(obj).__name__}: {obj!r}"
        if isinstance(obj, str):
            assert type(obj) is str, where
        if isinstance(obj, m.Quantity):
            assert type(obj.value) is float and type(obj.text) is str, where
        if isinstance(obj, Span):
            assert all(type(v) is int for v in (obj.line, obj.column, obj.length)), where
    assert seen > 100


# ---- units --------------------------------------------------------------------------------------
# (unit, value as written, SI value, dimension), computed from the definitions, not from units.py
UNIT_CASES = [
    ("km/h", 36.0, 10.0, "speed"),
    ("kph", 72.0, 20.0, "speed"),
    ("mph", 10.0, 4.4704, "speed"),
    ("m/s", 3.0, 3.0, "speed"),
    ("m/s^2", 2.5, 2.5, "acceleration"),
    ("m/s^3", 2.0, 2.0, "jerk"),
    ("rpm", 3000.0, 3000.0, "rotational_speed"),  # kept in rpm, by its definition
    ("g", 2.0, 19.6133, "acceleration"),
    ("ms", 250.0, 0.25, "time"),
    ("s", 3.0, 3.0, "time"),
    ("min", 2.0, 120.0, "time"),
    ("h", 1.5, 5400.0, "time"),
    ("Hz", 50.0, 50.0, "frequency"),
    ("N", 10.0, 10.0, "force"),
    ("kN", 2.5, 2500.0, "force"),
    ("kg", 1600.0, 1600.0, "mass"),
    ("t", 3.3, 3300.0, "mass"),
    ("%", 5.0, 0.05, "ratio"),
    ("deg", 180.0, math.pi, "angle"),
    ("rad", 1.0, 1.0, "angle"),
    ("degC", 25.0, 298.15, "temperature"),
    ("K", 300.0, 300.0, "temperature"),
    ("kPa", 101.325, 101325.0, "pressure"),
    ("Pa", 5.0, 5.0, "pressure"),
    ("hPa", 1013.25, 101325.0, "pressure"),
    ("bar", 2.0, 2e5, "pressure"),
    ("m", 100.0, 100.0, "length"),
    ("m^2", 2.05, 2.05, "area"),
    ("km", 1.5, 1500.0, "length"),
    ("N/kmh", -0.407, -0.407 * 3.6, "force_per_speed"),
    ("N/kph", 1.0, 3.6, "force_per_speed"),
    ("N/kmh^2", 0.0289, 0.0289 * 12.96, "force_per_speed2"),
    ("N/kph^2", 1.0, 12.96, "force_per_speed2"),
]


def test_unit_table_covers_every_unit():
    assert sorted(u for u, *_ in UNIT_CASES) == sorted(units.UNITS)


@pytest.mark.parametrize("unit, written, si, dimension", UNIT_CASES, ids=[c[0] for c in UNIT_CASES])
def test_unit_converts_to_si_when_parsed(unit, written, si, dimension):
    node = stmt(f"wait {written:g} {unit}")  # the parser converts; the checker judges the dimension
    assert node.duration.value == pytest.approx(si, rel=1e-12)
    assert node.duration.dimension == dimension
    assert node.duration.text == f"{written:g} {unit}"
    u = units.UNITS[unit]
    assert u.from_si(u.to_si(written)) == pytest.approx(written, rel=1e-12)


def test_celsius_offset():
    assert stmt("wait -40 degC").duration.value == pytest.approx(233.15)
    assert stmt("wait 0 degC").duration.value == pytest.approx(273.15)
    assert units.fmt(273.15 + 20.0, "temperature") == "20 degC"
    assert units.fmt(100 / 3.6, "speed") == "100 km/h"


def test_unit_suggestions():
    assert units.suggest("kmh") == "km/h"
    assert units.suggest("KN") == "kN"
    assert units.lookup("kmh") is None


# ---- the errors users meet most: exact text -----------------------------------------------------
SEQ = str(SEQUENCES / "t.mnv")  # a sequence beside the shipped ones, so "../vehicles/..." resolves
HEAD = 'sequence "t"\nvehicle "../vehicles/sedan_1600.toml"\n'


def syntax_error(text: str) -> str:
    with pytest.raises(SequenceSyntaxError) as info:
        parse(text, SEQ)
    return info.value.render()


def any_error(text: str) -> str:
    """Parse and check; whichever stage complains."""
    with pytest.raises((SourceError, SourceErrors)) as info:
        check_model(parse(text, SEQ))
    return info.value.render()


def test_error_misspelt_keyword():
    assert syntax_error(HEAD + "step a:\n    hodl 80 km/h for 10 s\n") == f"""\
{SEQ}:4:5: error: unknown keyword 'hodl'
        hodl 80 km/h for 10 s
        ^~~~
    hint: did you mean 'hold'?"""


def test_error_misspelt_keyword_inside_a_statement():
    assert syntax_error(HEAD + "step a:\n    coastdown form 125 km/h to 15 km/h\n") == f"""\
{SEQ}:4:15: error: unknown keyword 'form'
        coastdown form 125 km/h to 15 km/h
                  ^~~~
    hint: did you mean 'from'?"""


def test_error_unknown_statement():
    text = syntax_error("step a:\n    foo 80 km/h\n").splitlines()
    assert text[:3] == [f"{SEQ}:2:5: error: unknown statement 'foo'",
                        "        foo 80 km/h",
                        "        ^~~"]
    # the hint lists the statements (the language grows, so only the ones every version has)
    assert text[3].startswith("    hint: expected 'accelerate', ")
    assert all(f"'{w}'" in text[3] for w in ("check", "coast", "coastdown"))
    for word in ("hold", "repeat", "shift", "wait"):
        assert f"'{word}'" in text[3]
    assert len(text) == 4


def test_error_unknown_unit_with_did_you_mean():
    with pytest.raises(SequenceSemanticError) as info:
        parse(HEAD + "step a:\n    hold 80 kmh for 10 s\n", SEQ)
    assert info.value.render() == f"""\
{SEQ}:4:13: error: unknown unit 'kmh'
        hold 80 kmh for 10 s
                ^~~
    hint: did you mean 'km/h'?"""


def test_error_missing_unit_before_a_keyword():
    assert syntax_error(HEAD + "step a:\n    hold 80 for 10 s\n") == f"""\
{SEQ}:4:10: error: missing unit after the number 80
        hold 80 for 10 s
             ^~
    hint: write the unit after the number, e.g. 80 km/h or 80 s"""


def test_error_missing_unit_at_end_of_line():
    assert syntax_error("step a:\n    wait 10\n") == f"""\
{SEQ}:2:10: error: missing unit after the number 10
        wait 10
             ^~
    hint: write the unit after the number, e.g. 10 km/h or 10 s"""


def test_error_missing_unit_before_a_final_keyword():
    # 'timeout' is read as the unit of 80 (the line still parses); still a missing unit, not "unknown unit"
    with pytest.raises(SequenceSemanticError) as info:
        parse("step a:\n    accelerate to 80 timeout\n", SEQ)
    assert info.value.render() == f"""\
{SEQ}:2:19: error: missing unit after the number 80
        accelerate to 80 timeout
                      ^~
    hint: write the unit after the number, e.g. 80 km/h or 80 s"""


def test_error_wrong_dimension():
    assert any_error(HEAD + "step a:\n    hold 50 kg for 10 s\n") == f"""\
{SEQ}:4:10: error: the hold speed must be a speed (km/h, mph, m/s), got 50 kg (a mass)
        hold 50 kg for 10 s
             ^~~~~"""


def test_error_coastdown_must_run_downwards():
    assert any_error(HEAD + "step a:\n    accelerate to 130 km/h\n    coastdown from 50 km/h to 80 km/h\n") == f"""\
{SEQ}:5:31: error: a coastdown runs downwards: V2 (80 km/h) must be below V1 (50 km/h)
        coastdown from 50 km/h to 80 km/h
                                  ^~~~~~~"""
    assert "V2 (50 km/h) must be below V1 (50 km/h)" in any_error(
        HEAD + "step a:\n    accelerate to 130 km/h\n    coastdown from 50 km/h to 50 km/h\n")


def test_error_unexpected_indentation():
    assert syntax_error("step a:\n    hold 80 km/h for 10 s\n      wait 5 s\n") == f"""\
{SEQ}:3:1: error: unexpected indentation
          wait 5 s
    ^
    hint: only the statements of a step, a repeat or a monitor block are indented"""


def test_error_dedent_to_no_block():
    assert syntax_error("step a:\n    hold 80 km/h for 10 s\n  wait 5 s\n") == f"""\
{SEQ}:3:1: error: this line's indentation matches no enclosing block
      wait 5 s
    ^
    hint: indent each block consistently (4 spaces is usual)"""


def test_error_block_not_indented():
    assert syntax_error("step a:\nwait 1 s\n") == f"""\
{SEQ}:2:1: error: expected an indented block after the line that ends in ':'
    wait 1 s
    ^~~~
    hint: indent the statements of a step, a repeat or a monitor block (4 spaces is usual)"""


@pytest.mark.parametrize("text", ["step a:", "step a:\n", "step a:   # a comment",
                                  "step a:\n\n# nothing follows\n  \n"])
def test_error_unexpected_end_of_file(text):
    assert syntax_error(text) == f"""\
{SEQ}:1:8: error: unexpected end of file
    {text.splitlines()[0]}
           ^
    hint: expected an indented block"""


def test_error_end_of_line_inside_a_statement():
    assert syntax_error("step a:\n    hold 80 km/h for\n") == f"""\
{SEQ}:2:21: error: unexpected end of line
        hold 80 km/h for
                        ^
    hint: expected a name, a number"""


def test_error_unclosed_string():
    assert syntax_error('sequence "abc\n') == f"""\
{SEQ}:1:10: error: this string has no closing '"'
    sequence "abc
             ^~~~
    hint: a string ends on the line it starts"""


def test_error_header_after_a_step():
    assert syntax_error('step a:\n    wait 1 s\nvehicle "x.toml"\n') == f"""\
{SEQ}:3:1: error: 'vehicle' belongs to the header, before the first step or monitor
    vehicle "x.toml"
    ^~~~~~~
    hint: move this line to the top of the file"""


def test_error_header_given_twice():
    with pytest.raises(SequenceSemanticError) as info:
        parse('sequence "a"\nsequence "b"\n', SEQ)
    assert info.value.render() == f"""\
{SEQ}:2:10: error: 'sequence' is given twice
    sequence "b"
             ^~~
    hint: a sequence's header names each setting once"""


def test_error_check_inside_repeat():
    with pytest.raises(SequenceSemanticError) as info:
        parse("step a:\n    repeat 2:\n        wait 1 s\n        check max speed < 10 km/h\n", SEQ)
    assert info.value.render() == f"""\
{SEQ}:4:9: error: checks belong to the step, not inside a repeat
            check max speed < 10 km/h
            ^~~~~~~~~~~~~~~~~~~~~~~~~
    hint: move the check out of the repeat block; it is judged for every repetition"""


def test_error_unknown_signal_with_did_you_mean():
    assert any_error(HEAD + "step a:\n    coast until sped < 10 km/h\n") == f"""\
{SEQ}:4:17: error: unknown signal 'sped'
        coast until sped < 10 km/h
                    ^~~~
    hint: did you mean 'speed'?"""


def test_error_missing_vehicle_file():
    assert any_error('vehicle "nothere.toml"\nstep a:\n    wait 1 s\n') == f"""\
{SEQ}:1:9: error: vehicle file not found: {SEQUENCES / 'nothere.toml'}
    vehicle "nothere.toml"
            ^~~~~~~~~~~~~~
    hint: paths are relative to the sequence file's folder"""


def test_error_no_vehicle_at_all():
    assert any_error("step a:\n    wait 1 s\n") == f"""\
{SEQ}:1:1: error: the sequence names no vehicle
    step a:
    ^
    hint: add a line such as: vehicle "../vehicles/sedan_1600.toml", or pass --vehicle FILE"""


def test_several_errors_are_reported_together():
    with pytest.raises(SourceErrors) as info:
        check_model(parse(HEAD + "step a:\n    hold 50 kg for 10 s\n    coast until sped < 10 km/h\n", SEQ))
    rendered = info.value.render().splitlines()
    heads = [line for line in rendered if line.startswith(SEQ)]
    assert heads == [f"{SEQ}:4:10: error: the hold speed must be a speed (km/h, mph, m/s), got 50 kg (a mass)",
                     f"{SEQ}:5:17: error: unknown signal 'sped'"]


# ---- vehicle files ------------------------------------------------------------------------------
SEDAN_TEXT = (VEHICLES / "sedan_1600.toml").read_text(encoding="utf-8")


def vehicle_error(tmp_path: Path, vehicle_text: str) -> tuple[str, str]:
    """Check the sample sequence against a modified copy of the sedan; (rendered error, vehicle path)."""
    vehicle = tmp_path / "veh.toml"
    vehicle.write_text(vehicle_text, encoding="utf-8")
    seq = tmp_path / "seq.mnv"
    seq.write_text((SEQUENCES / "coastdown.mnv").read_text(encoding="utf-8")
                   .replace('"../vehicles/sedan_1600.toml"', '"veh.toml"'), encoding="utf-8")
    with pytest.raises((SourceError, SourceErrors)) as info:
        check_sequence(seq)
    return info.value.render(), str(vehicle)


def test_vehicle_value_out_of_range_points_at_the_value(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("test_mass_kg = 1600.0", "test_mass_kg = -5"))
    assert text == f"""\
{veh}:6:16: error: mass.test_mass_kg = -5 is out of range: it must be greater than 100
    test_mass_kg = -5
                   ^~"""


@pytest.mark.parametrize("written, said, hint", [
    ('"1600"', "a number is wanted here, not text", "\n    hint: write it without quotes"),
    ("true", "a number is wanted here, not true or false", ""),
    ("[1600.0]", "a number is wanted here, not a list", ""),
])
def test_a_value_of_another_type_is_an_error_never_converted(tmp_path, written, said, hint):
    """params/strict.py: pydantic's lax mode had taken "1600" for 1600.0 and true for 1.0."""
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("test_mass_kg = 1600.0", f"test_mass_kg = {written}"))
    assert text == f"""\
{veh}:6:16: error: mass.test_mass_kg: {said}
    test_mass_kg = {written}
                   {"^" + "~" * (len(written) - 1)}{hint}"""


def test_a_whole_number_is_a_number_but_a_decimal_is_no_whole_number(tmp_path):
    """A decimal key takes `1600` (TOML's integer) as 1600.0; a whole-number key refuses `2.0`."""
    import tomllib

    from maneuver.params.bench import Bench, resolve_bench
    from maneuver.params.vehicle import load_vehicle

    veh = tmp_path / "v.toml"
    veh.write_text(SEDAN_TEXT.replace("test_mass_kg = 1600.0", "test_mass_kg = 1600"), encoding="utf-8")
    assert load_vehicle(veh).mass.test_mass_kg == 1600.0
    table = tomllib.loads(Path(resolve_bench("single_roller_2wd")).read_text(encoding="utf-8"))
    assert Bench.model_validate({**table, "encoder_delay_steps": 2}).encoder_delay_steps == 2
    with pytest.raises(ValueError) as info:
        Bench.model_validate({**table, "encoder_delay_steps": 2.0})
    assert "encoder_delay_steps" in str(info.value) and "int_type" in str(info.value)


def test_vehicle_value_above_range(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("radius_m = 0.31", "radius_m = 3.1   # oops"))
    assert text == f"""\
{veh}:15:12: error: wheels.radius_m = 3.1 is out of range: it must be at most 0.8
    radius_m = 3.1   # oops
               ^~~"""


@pytest.mark.parametrize("written, line, col", [
    ("[mass]\ntest_mass_kg = -5", 6, 16),
    ("mass = { test_mass_kg = -5 }", 5, 25),
    ("mass.test_mass_kg = -5", 5, 21),
])
def test_vehicle_value_position_in_every_toml_form(tmp_path, written, line, col):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("[mass]\ntest_mass_kg = 1600.0", written))
    assert text.startswith(f"{veh}:{line}:{col}: error: mass.test_mass_kg = -5 is out of range")
    assert text.splitlines()[2] == "    " + " " * (col - 1) + "^~"


def test_vehicle_unknown_key_with_did_you_mean(tmp_path):
    # the misspelt key is the one error: the "missing test_mass_kg" it causes is not reported again
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("test_mass_kg = 1600.0", "test_mas_kg = 1600.0"))
    assert text == f"""\
{veh}:6:15: error: unknown vehicle parameter 'mass.test_mas_kg'
    test_mas_kg = 1600.0
                  ^~~~~~
    hint: did you mean 'test_mass_kg'?"""


def test_vehicle_unknown_table_with_did_you_mean(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("[wheels]", "[wheel]"))
    assert text == f"""\
{veh}:14:1: error: unknown vehicle parameter 'wheel'
    [wheel]
    ^~~~~~~
    hint: did you mean 'wheels'?"""


def test_vehicle_missing_key_points_at_its_table(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("radius_m = 0.31\n", ""))
    assert text == f"""\
{veh}:14:1: error: missing vehicle parameter 'wheels.radius_m'
    [wheels]
    ^~~~~~~~"""


def test_vehicle_toml_syntax_error(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("f0_N = 142.0", "f0_N = 142.0 N"))
    assert text == f"""\
{veh}:10:14: error: not valid TOML: Expected newline or end of document after a statement
    f0_N = 142.0 N
                 ^
    hint: one 'key = value' a line; a value has no unit (the unit is in the key's name: test_mass_kg = 1600.0)"""


def test_vehicle_toml_unclosed_table(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("[mass]", "[mass"))
    assert text == f"""\
{veh}:5:6: error: not valid TOML: Expected ']' at the end of a table declaration
    [mass
         ^"""


def test_vehicle_toml_key_given_twice(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("test_mass_kg = 1600.0",
                                                           "test_mass_kg = 1600.0\ntest_mass_kg = 1500.0"))
    assert text == f"""\
{veh}:7:1: error: not valid TOML: Cannot overwrite a value
    test_mass_kg = 1500.0
    ^
    hint: this key is given twice"""


def test_vehicle_wrong_type(tmp_path):
    text, veh = vehicle_error(tmp_path, SEDAN_TEXT.replace("test_mass_kg = 1600.0", 'test_mass_kg = "heavy"'))
    assert text.startswith(f"{veh}:6:16: error: mass.test_mass_kg: a number is wanted here, not text")


def test_vehicle_override_file_missing(tmp_path):
    with pytest.raises(SourceErrors) as info:
        check_sequence(SEQUENCES / "coastdown.mnv", vehicle=tmp_path / "none.toml")
    assert [type(e) for e in info.value.errors] == [ConfigFileError]
    assert info.value.render() == f"{tmp_path / 'none.toml'}:1:1: error: vehicle file not found"


def test_sequence_file_missing(tmp_path):
    with pytest.raises(SequenceSyntaxError) as info:
        parse_file(tmp_path / "none.mnv")
    assert info.value.render() == f"{tmp_path / 'none.mnv'}:1:1: error: no such file"


def test_every_error_is_a_maneuver_error():
    for cls in (SequenceSyntaxError, SequenceSemanticError, ConfigFileError, SourceErrors):
        assert issubclass(cls, ManeuverError)


# ---- command line -------------------------------------------------------------------------------
def maneuver(*args, cwd: Path):
    env = dict(os.environ, NO_COLOR="1", COLUMNS="40")  # a narrow terminal must not wrap the messages
    return subprocess.run([sys.executable, "-m", "maneuver", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)


def test_cli_check_bad_sequence_exits_2_with_positions(tmp_path):
    bad = tmp_path / "bad.mnv"
    bad.write_text(f'vehicle "{VEHICLES / "sedan_1600.toml"}"\nstep a:\n    hodl 80 km/h for 10 s\n',
                   encoding="utf-8")
    dim = tmp_path / "dim.mnv"
    dim.write_text(f'vehicle "{VEHICLES / "sedan_1600.toml"}"\nstep a:\n    accelerate to 130 km/h\n'
                   "    coastdown from 50 km/h to 80 km/h\n", encoding="utf-8")
    proc = maneuver("check", bad, SEQUENCES / "coastdown.mnv", dim, tmp_path / "none.mnv", cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    err = proc.stderr.splitlines()
    assert f"{bad}:3:5: error: unknown keyword 'hodl'" in err
    assert "    hint: did you mean 'hold'?" in err
    assert f"{dim}:4:31: error: a coastdown runs downwards: V2 (80 km/h) must be below V1 (50 km/h)" in err
    assert f"{tmp_path / 'none.mnv'}:1:1: error: no such file" in err
    assert f"{SEQUENCES / 'coastdown.mnv'}: ok" in proc.stdout


def test_cli_check_bad_vehicle_exits_2(tmp_path):
    vehicle = tmp_path / "veh.toml"
    vehicle.write_text(SEDAN_TEXT.replace("test_mass_kg = 1600.0", "test_mass_kg = -5"), encoding="utf-8")
    proc = maneuver("check", "--vehicle", vehicle, SEQUENCES / "coastdown.mnv", cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"{vehicle}:6:16: error: mass.test_mass_kg = -5 is out of range")


def test_cli_check_good_sequence_exits_0(tmp_path):
    proc = maneuver("check", SEQUENCES / "coastdown.mnv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


# ---- regressions: inputs that once crashed the checker ------------------------------------------
def test_overlong_vehicle_file_name_is_not_found_not_a_crash():
    name = "a" * 300 + ".toml"  # longer than the OS allows a file name to be
    text = any_error(f'vehicle "{name}"\nbench "{name}"\nstep a:\n    wait 1 s\n')
    assert text.startswith(f"{SEQ}:1:9: error: vehicle file not found: ")
    assert f"{SEQ}:2:7: error: bench file '{name}' is outside the allowed folders" in text  # not one of the lab's


def test_gear_compared_with_a_quantity_is_reported():
    assert any_error(HEAD + "monitor:\n    gear < 5 % else stop\n").startswith(
        f"{SEQ}:4:12: error: 'gear' is a count; the value it is compared with must be a count")


def test_dimension_names_read_as_english():
    assert any_error(HEAD + "monitor:\n    accel < 5 deg else stop\n").splitlines()[0] == (
        f"{SEQ}:4:13: error: 'accel' is an acceleration; the value it is compared with must be an acceleration "
        "(m/s^2), got 5 deg (an angle)")


def test_wrong_timeout_is_one_error_not_two():
    text = any_error(HEAD + "step a timeout -5 km/h:\n    hold 10 km/h for 1 s timeout -5 N\n")
    assert [line for line in text.splitlines() if line.startswith(SEQ)] == [
        f"{SEQ}:3:16: error: a timeout must be a time (s, min, h), got -5 km/h (a speed)",
        f"{SEQ}:4:34: error: a timeout must be a time (s, min, h), got -5 N (a force)",
    ]


@pytest.mark.parametrize("step_s", [0.0, -0.01, 1.0])
def test_command_line_timestep_out_of_range_is_reported(step_s):
    seq = parse(HEAD + "record at 10 Hz\nstep a:\n    wait 1 s\n", SEQ)
    with pytest.raises(SourceErrors) as info:
        check_model(seq, timestep_s=step_s)
    assert info.value.render().startswith(f"{SEQ}:1:1: error: the timestep must lie between 0.1 ms and 100 ms, got ")
    assert check_model(seq, timestep_s=0.001).timestep_s == 0.001


def test_cli_run_with_a_zero_step_exits_2(tmp_path):
    seq = tmp_path / "rec.mnv"
    seq.write_text(f'vehicle "{VEHICLES / "sedan_1600.toml"}"\nrecord at 10 Hz\nstep a:\n    wait 1 s\n',
                   encoding="utf-8")
    proc = maneuver("run", seq, "--step", "0ms", "--out", tmp_path / "out", "--quiet", cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"{seq}:1:1: error: the timestep must lie between 0.1 ms and 100 ms, got 0 ms")
    assert not (tmp_path / "out").exists()
