"""Parameters (issue 19, item 1): `param NAME = DEFAULT`, used where a quantity or a count stands,
with values from --set, a study (vary/sample, a regress matrix) or the default; every use checked,
the error at the use with a note at the value's origin."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from maneuver.dsl.parser import parse
from maneuver.errors import SourceErrors
from maneuver.model import sequence as m
from maneuver.plan import check_model
from maneuver.plan import variation

from conftest import ROOT

SEQ = str(ROOT / "sequences" / "params_test.mnv")  # beside the shipped ones: "../vehicles/..." resolves
TEXT = '''sequence "parameters"
vehicle "../vehicles/sedan_1600.toml"
param v_high = 125 km/h
param passes = 2
param settle = 30 s

step a:
    accelerate to v_high
    repeat passes:
        hold 80 km/h for settle
    accelerate to v_high
    coastdown from 90 km/h to 20 km/h
    check max speed < v_high
    check speed > target_speed during last 1 s
'''


def plan(text: str = TEXT, **kw):
    return check_model(parse(text, SEQ), **kw)


def errors(text: str = TEXT, **kw) -> list:
    with pytest.raises(SourceErrors) as info:
        plan(text, **kw)
    return info.value.errors


def test_param_lines_and_their_uses_parse():
    seq = parse(TEXT, SEQ)
    assert [(p.name, p.default.text, p.span.line, p.span.column) for p in seq.params] == [
        ("v_high", "125 km/h", 3, 7), ("passes", "2", 4, 7), ("settle", "30 s", 5, 7)]
    body = seq.steps[0].body
    assert body[0].speed == m.ParamRef("v_high", body[0].speed.span)
    assert body[1].count == m.ParamRef("passes", body[1].count.span, "count")


def test_the_defaults_stand_where_the_names_do():
    p = plan()
    body, checks = p.sequence.steps[0].body, p.sequence.steps[0].checks
    assert body[0].speed.value == pytest.approx(125 / 3.6) and body[0].speed.text == "125 km/h"
    assert body[1].count == 2 and body[1].body[0].duration.value == 30.0
    assert checks[0].value.text == "125 km/h"
    # a bare name that is no parameter's, compared with a signal, is the signal: speed - target_speed > 0
    assert checks[1].signal.op == "-" and checks[1].signal.other.name == "target_speed"


def test_set_gives_a_value_in_any_unit_of_the_dimension():
    p = plan(params={"v_high": "80mph", "passes": "3"})
    assert p.sequence.steps[0].body[0].speed.value == pytest.approx(80 * 0.44704)
    assert p.sequence.steps[0].body[1].count == 3


def test_a_value_out_of_range_is_an_error_at_every_use_with_a_note_at_its_origin():
    found = errors(params={"v_high": "210 km/h"})
    assert [(e.span.line, e.span.column) for e in found] == [(8, 19), (11, 19)]
    assert found[0].message == "the target speed 210 km/h exceeds the bench's speed limit of 200 km/h"
    (note,) = found[0].notes
    assert note.path == "<command line>" and note.message == "v_high = 210 km/h from --set v_high=210 km/h"
    assert "note: v_high = 210 km/h" in found[0].render()


def test_a_default_out_of_range_has_its_note_at_the_param_line():
    found = errors(TEXT.replace("v_high = 125 km/h", "v_high = 205 km/h"))
    assert [(n.path, n.span.line, n.span.column) for n in found[0].notes] == [(SEQ, 3, 7)]
    assert found[0].notes[0].message == "v_high = 205 km/h, its default"


def test_set_in_the_wrong_dimension_or_for_no_parameter_is_an_error_at_its_origin():
    found = errors(params={"settle": "5 kg", "v_hihg": "1 km/h", "passes": "abc"})
    by_line = {(e.span.line, e.span.column): e for e in found}
    assert by_line[(5, 7)].message == ("settle = 5 kg from --set settle=5 kg: 5 kg is a mass, but 'settle' is a time "
                                      "(its default is 30 s)")
    assert by_line[(1, 1)].message == "--set v_hihg=1 km/h: the sequence has no parameter 'v_hihg'"
    assert by_line[(1, 1)].hint == "did you mean 'v_high'?"
    assert by_line[(4, 7)].message == "--set passes=abc (from the command line): 'abc' is not a number with its unit"


def test_a_count_must_be_a_whole_number_of_one_or_more():
    (e,) = errors(params={"passes": "0"})
    assert (e.span.line, e.span.column) == (9, 12)
    assert e.message == "'passes' = 0 stands where a count stands: a whole number, 1 or more"


def test_an_unknown_name_where_a_quantity_stands():
    (e,) = errors(TEXT.replace("for settle", "for setle"))
    assert (e.span.line, e.span.column, e.message, e.hint) == (10, 26, "unknown parameter 'setle'",
                                                              "did you mean 'settle'?")
    (e,) = errors(TEXT.replace("> target_speed", "> target_sped"))
    assert e.message == "unknown parameter or signal 'target_sped'" and e.hint == "did you mean 'target_speed'?"


def test_a_study_varies_a_parameter_in_its_defaults_unit_and_is_checked_at_its_extremes():
    study = TEXT.replace("param settle = 30 s\n", "param settle = 30 s\nvary v_high in [100, 130]\n")
    sets = variation.expand(parse(study, SEQ).variations, frozenset({"v_high", "passes", "settle"}))
    assert [ps.values for ps in sets] == [(("v_high", 100.0),), (("v_high", 130.0),)]
    one = plan(study, variation={"v_high": 130.0})  # one run of the study, as maneuver regress checks it
    assert one.sequence.steps[0].body[0].speed.value == pytest.approx(130 / 3.6)
    plan(study)  # both ends within the bench's limit
    found = errors(study.replace("[100, 130]", "[100, 205]"))
    assert [(e.span.line, e.span.column) for e in found] == [(9, 19), (12, 19)]
    assert found[0].notes[0].span.line == 6 and "in this run of the study" in found[0].notes[0].message


def test_a_matrix_may_name_a_sequences_parameter():
    vary = m.Vary("v_high", (100.0, 110.0), m.Span(1, 1, 1))
    assert [ps.as_dict() for ps in variation.expand((vary,), params=None)] == [{"v_high": 100.0}, {"v_high": 110.0}]
    with pytest.raises(variation.VariationError):
        variation.expand((vary,))  # a sequence without that parameter


def test_cli_set_on_check(tmp_path):
    path = ROOT / "sequences" / "coastdown.mnv"
    text = path.read_text(encoding="utf-8").replace("coastdown from 125 km/h", "coastdown from v1")
    text = text.replace('vehicle "../vehicles/', f'vehicle "{ROOT}/vehicles/', 1)
    lines = text.split("\n")
    first_step = next(i for i, line in enumerate(lines) if line.startswith("step"))
    lines.insert(first_step, "param v1 = 125 km/h\n")
    seq = tmp_path / "p.mnv"
    seq.write_text("\n".join(lines), encoding="utf-8")
    env = dict(os.environ, NO_COLOR="1")
    ok = subprocess.run([sys.executable, "-m", "maneuver", "check", str(seq), "--set", "v1=120km/h"],
                        capture_output=True, text=True, env=env, timeout=120)
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run([sys.executable, "-m", "maneuver", "check", str(seq), "--set", "v1=20 kg"],
                         capture_output=True, text=True, env=env, timeout=120)
    assert bad.returncode == 2 and "v1 = 20 kg from --set v1=20 kg: 20 kg is a mass" in bad.stderr
    assert bad.stderr.rstrip().endswith(": 1 error")


def test_a_regress_matrix_varies_a_sequences_parameter(tmp_path):
    (tmp_path / "s.mnv").write_text(f'vehicle "{ROOT}/vehicles/sedan_1600.toml"\nparam v_high = 125 km/h\n'
                                    "step a:\n    accelerate to v_high\n", encoding="utf-8")
    (tmp_path / "m.toml").write_text('name = "p"\n[[runs]]\nsequences = ["s.mnv"]\nvary = { v_high = [100, 210] }\n',
                                     encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "maneuver", "regress", str(tmp_path / "m.toml"), "--dry-run",
                           "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, NO_COLOR="1"), cwd=tmp_path)
    out = proc.stdout + proc.stderr
    assert "s__0000: ok" in out and "s__0001: error" in out, out
    assert "s.mnv:4:19: error: the target speed 210 km/h exceeds the bench's speed limit of 200 km/h" in out
    assert "note: v_high = 210 km/h in this run of the study" in out
