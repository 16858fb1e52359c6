"""Conditions: `not`, parentheses, `and` before `or`; `until CONDITION` on `hold` and `accelerate`
(issue 19, item 3)."""

from __future__ import annotations

import pytest

from maneuver.dsl.parser import parse
from maneuver.errors import SourceErrors
from maneuver.model import sequence as m
from maneuver.scheduler.conditions import describe

from conftest import plan_from_text, run


def until(text: str) -> m.Condition:
    return parse(f"step a:\n    coast until {text}\n").steps[0].body[0].until


def test_not_binds_tighter_than_and_which_binds_tighter_than_or():
    cond = until("not speed > 50 km/h and gear >= 3 or time > 5 s")
    assert isinstance(cond, m.AnyOf) and isinstance(cond.terms[0], m.AllOf)
    first = cond.terms[0].terms[0]
    assert isinstance(first, m.Not) and isinstance(first.term, m.Compare) and first.term.signal.name == "speed"
    assert first.span.column == 17  # the 'not'


def test_parentheses_group_and_not_applies_to_a_group():
    cond = until("not (speed > 50 km/h or gear >= 3) and time > 5 s")
    assert isinstance(cond, m.AllOf)
    assert isinstance(cond.terms[0], m.Not) and isinstance(cond.terms[0].term, m.AnyOf)
    assert describe(cond) == "not (speed > 50 km/h or gear >= 3) and time > 5 s"
    grouped, plain = until("((speed > 1 km/h))"), until("speed > 1 km/h")
    assert isinstance(grouped, m.Compare) and (grouped.op, grouped.value.value) == (plain.op, plain.value.value)
    assert describe(until("not not speed < 3 km/h")) == "not not speed < 3 km/h"


def test_between_keeps_its_and():
    cond = until("speed between 10 km/h and 20 km/h and not gear >= 3")
    assert isinstance(cond, m.AllOf) and isinstance(cond.terms[0], m.Between) and isinstance(cond.terms[1], m.Not)


def test_until_on_hold_and_accelerate():
    body = parse("step a:\n    accelerate to 100 km/h at 1 m/s^2 until speed > 50 km/h timeout 60 s\n"
                 "    hold 80 km/h for 10 s until not (speed > 5 km/h)\n    hold 80 km/h for 10 s\n").steps[0].body
    assert body[0].until.value.text == "50 km/h" and body[0].timeout.text == "60 s" and body[0].rate.text == "1 m/s^2"
    assert isinstance(body[1].until, m.Not)
    assert body[2].until is None


def test_the_checker_looks_inside_not_and_until(tmp_path):
    with pytest.raises(SourceErrors) as info:
        plan_from_text("step a:\n    hold 80 km/h for 10 s until not (sped > 5 km/h)\n"
                       "    accelerate to 90 km/h until speed > 5 s\n", tmp_path)
    found = [(e.span.line, e.span.column, e.message) for e in info.value.errors]
    assert found[0][:2] == (2, 38) and found[0][2] == "unknown signal 'sped'"
    assert found[1][:2] == (3, 41) and "the value it is compared with must be a speed" in found[1][2]


def test_a_hold_ends_when_its_until_holds_and_an_accelerate_too(tmp_path):
    plan = plan_from_text("step a:\n    hold 30 km/h for 600 s until time > 20 s\n"
                          "    accelerate to 150 km/h until speed > 60 km/h or time > 500 s\n"
                          "    hold 50 km/h for 5 s until not (speed >= 0 km/h)\n", tmp_path)
    res = run(plan)
    assert res.verdict == "passed"
    # the first hold would take 10 minutes; its until ends it at 20 s, the accelerate at 60 km/h (well
    # before 150 km/h), and the last hold's until never holds, so it runs its 5 s
    assert 20.0 < res.duration_s < 120.0


def test_a_reading_gives_each_form_of_signal_with_its_own_type():
    """record/reading.py (compiled): a signal, its absolute value, a difference, a ratio (infinite over
    zero), read from the live record each time; a gear stays an int, so a check's result reads as before."""
    from maneuver.record.signals import Signals
    from maneuver.record.windows import WindowStats, observe_all
    from maneuver.scheduler.conditions import reader

    sig = Signals()
    sig.gear, sig.accel_mps2, sig.slip_fl, sig.slip_fr = 3, -2.5, 0.25, 0.0
    ref = until("gear >= 3").signal
    gear, accel = reader(ref, sig), reader(until("abs(accel) > 1 m/s^2").signal, sig)
    diff = reader(until("slip.front_left - slip.front_right > 0.1").signal, sig)
    ratio = reader(until("slip.front_left / slip.front_right > 2").signal, sig)
    assert (gear(), type(gear())) == (3, int)
    assert accel() == 2.5 and diff() == 0.25 and ratio() == float("inf")
    sig.slip_fr, sig.gear = 0.125, 4
    assert ratio() == 2.0 and diff() == 0.125 and gear() == 4  # read now, not when made
    window = WindowStats(m.Window("step", None), 0.01)
    observe_all([(gear, window)], 0.0, 1.0)
    sig.gear = 2
    observe_all([(gear, window)], 0.01, 1.01)
    assert (window.vmax, window.tmax, window.vmin, window.tmin, window.n) == (4, 1.0, 2, 1.01, 2)
    assert type(window.vmax) is int and window.total == 6.0
