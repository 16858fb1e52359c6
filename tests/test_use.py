"""Shared procedures and `use` (issue 19, item 2): a call is its procedure's statements, with the
arguments in place of the parameters; errors point at the procedure's file and line and at the
call; events.jsonl and result.json name the procedure and the call."""

from __future__ import annotations

import json

import pytest

from maneuver.errors import SourceErrors
from maneuver.model import sequence as m
from maneuver.plan import check_sequence
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

from conftest import ROOT

SEDAN = ROOT / "vehicles" / "sedan_1600.toml"
COMMON = """# the lab's procedures
procedure warm_up(speed = 80 km/h, time = 5 min):
    shift neutral
    hold speed for time
    check max speed < 150 km/h

procedure settle(at = 60 km/h):
    warm_up(speed = at, time = 5 s)
    wait 1 s
"""


def files(tmp_path, main: str, common: str = COMMON):
    (tmp_path / "common").mkdir(exist_ok=True)
    (tmp_path / "common" / "warmup.mnv").write_text(common, encoding="utf-8")
    path = tmp_path / "main.mnv"
    path.write_text(f'use "common/warmup.mnv"\nvehicle "{SEDAN}"\n' + main, encoding="utf-8")
    return path


def test_a_call_is_its_procedures_statements_with_the_arguments(tmp_path):
    plan = check_sequence(files(tmp_path, "step a:\n    warm_up(speed = 100 km/h)\n    check max speed < 120 km/h\n"
                                          "    settle()\n"))
    step = plan.sequence.steps[0]
    assert [type(n) for n in step.body] == [m.ShiftNeutral, m.Hold, m.ShiftNeutral, m.Hold, m.Wait]
    hold = step.body[1]
    assert (hold.speed.text, hold.duration.text) == ("100 km/h", "5 min")  # the argument, and the default
    assert step.body[3].speed.text == "60 km/h" and step.body[3].duration.text == "5 s"  # through a call in a call
    # the checks in the order they are written: the call's where the call stands
    assert [c.value.text for c in step.checks] == ["150 km/h", "120 km/h", "150 km/h"]
    assert step.calls == (("warm_up", 4), ("settle", 6))
    assert hold.span.origin.path.endswith("warmup.mnv") and hold.span.line == 4


def test_an_error_inside_a_used_file_points_at_its_line_and_at_every_call(tmp_path):
    path = files(tmp_path, "step a:\n    settle(at = 250 km/h)\n")
    with pytest.raises(SourceErrors) as info:
        check_sequence(path)
    (e,) = info.value.errors
    # a value out of range stands at the argument that gives it, with a note where the procedure uses it
    assert (e.path, e.span.line, e.span.column) == (str(path), 4, 17)
    assert e.message == "the hold speed 250 km/h exceeds the bench's speed limit of 200 km/h"
    (note,) = e.notes
    assert (note.path.endswith("common/warmup.mnv"), note.span.line, note.span.column) == (True, 8, 21)
    assert note.message == "as 'at' of the procedure 'settle'"
    # a statement of the used file that cannot pass stands there, with a note at the call
    path = files(tmp_path, "step a:\n    settle()\n", COMMON.replace("wait 1 s", "accelerate to 220 km/h"))
    with pytest.raises(SourceErrors) as info:
        check_sequence(path)
    (e,) = info.value.errors
    assert (e.path.endswith("common/warmup.mnv"), e.span.line, e.span.column) == (True, 9, 19)
    assert [(n.path, n.span.line, n.message) for n in e.notes] == [(str(path), 4, "in the procedure 'settle', called here")]
    assert "note: in the procedure 'settle', called here" in e.render()


def test_a_procedure_of_the_sequences_own_file(tmp_path):
    path = tmp_path / "own.mnv"
    path.write_text(f'vehicle "{SEDAN}"\nprocedure pass(v = 90 km/h):\n    accelerate to v\n\n'
                    "step a:\n    pass()\n    pass(v = 210 km/h)\n", encoding="utf-8")
    with pytest.raises(SourceErrors) as info:
        check_sequence(path)
    (e,) = info.value.errors
    assert (e.path, e.span.line, e.span.column) == (str(path), 7, 14)  # at the argument, in the call
    assert e.message == "the target speed 210 km/h exceeds the bench's speed limit of 200 km/h"


def test_a_use_that_is_not_a_mnv_file_is_refused(tmp_path):
    path = tmp_path / "x.mnv"
    path.write_text(f'use "settings.py"\nvehicle "{SEDAN}"\nstep a:\n    wait 1 s\n', encoding="utf-8")
    with pytest.raises(SourceErrors) as info:
        check_sequence(path)
    assert info.value.errors[0].message == "a used file is a .mnv file of procedures, not 'settings.py'"


def test_a_used_file_holds_procedures_only(tmp_path):
    path = files(tmp_path, "step a:\n    warm_up()\n", COMMON + "step b:\n    wait 1 s\n")
    with pytest.raises(SourceErrors) as info:
        check_sequence(path)
    (e,) = info.value.errors
    assert e.path.endswith("warmup.mnv") and e.span.line == 10 and e.message.startswith("a used file holds procedures")


def test_events_and_result_name_the_procedure_and_the_call(tmp_path):
    path = files(tmp_path, "step a:\n    warm_up(speed = 50 km/h, time = 3 s)\n    wait 1 s\n")
    run_plan(check_sequence(path), tmp_path / "out", RunOptions(noise=False))
    events = [json.loads(line) for line in (tmp_path / "out" / "events.jsonl").read_text().splitlines()]
    statements = [e for e in events if e["event"] == "statement"]
    assert statements[1]["text"] == "hold 50 km/h for 3 s"  # as it runs: the arguments in place of the names
    assert (statements[1]["procedure"], statements[1]["called_at"], statements[1]["line"]) == ("warm_up", 4, 4)
    assert statements[1]["file"].endswith("common/warmup.mnv")
    assert "procedure" not in statements[2] and statements[2]["line"] == 5
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["verdict"] == "passed"
    assert result["steps"][0]["calls"] == [{"procedure": "warm_up", "line": 4}]


def test_an_editor_sees_an_error_of_a_used_file_at_the_call(tmp_path):
    from maneuver.lang.diagnose import diagnostics

    path = files(tmp_path, "step a:\n    settle()\n", COMMON.replace("wait 1 s", "accelerate to 220 km/h"))
    (d,) = diagnostics(path.read_text(encoding="utf-8"), path)
    assert (d.range.start.line, d.range.start.character) == (3, 4)  # the call, 0-based
    assert d.message.split(": ", 1)[0].endswith("common/warmup.mnv:9:19")
    assert d.related_information[0].location.range.start.line == 8  # the statement in the used file


def test_the_results_database_records_the_used_files_as_inputs(tmp_path):
    from maneuver.history.inputs import input_paths

    path = files(tmp_path, "step a:\n    warm_up()\n")
    roles = input_paths({"sequence": {"path": str(path)}, "vehicle": {"path": str(SEDAN)}}, tmp_path)
    assert ("use", str(tmp_path / "common" / "warmup.mnv")) in roles


def test_a_procedures_count_takes_a_whole_number(tmp_path):
    path = tmp_path / "n.mnv"
    path.write_text(f'vehicle "{SEDAN}"\nprocedure again(n = 2):\n    repeat n:\n        wait 1 s\n\n'
                    "step a:\n    again()\n    again(n = 3)\n    again(n = 2 s)\n", encoding="utf-8")
    with pytest.raises(SourceErrors) as info:
        check_sequence(path)
    (e,) = info.value.errors
    assert (e.span.line, e.span.column, e.message) == (9, 15, "'n' = 2 s stands where a count stands: a whole "
                                                              "number, 1 or more")
    good = tmp_path / "g.mnv"
    good.write_text(path.read_text().replace("    again(n = 2 s)\n", ""), encoding="utf-8")
    assert [n.count for n in check_sequence(good).sequence.steps[0].body] == [2, 3]
