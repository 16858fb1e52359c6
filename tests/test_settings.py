"""The settings of `set` statements (maneuver/settings/): one class each, reached from a grammar
alternative of its own, with a text that parses back to the same node, and an effect on a run."""

from __future__ import annotations

import dataclasses

import pytest
from lark import Token, Tree

from maneuver.dsl.grammar import parser
from maneuver.dsl.parser import parse
from maneuver.dsl.transformer import ToModel
from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.settings import SETTINGS

from conftest import ROOT, plan_from_text, run

# what -> settings as written after `set` (and as events.jsonl's `set` events write them)
SAMPLES = {
    "wind": ["wind 3 m/s", "wind 3 m/s from 180 deg"],
    "grade": ["grade 2 %", "grade 0.02"],
    "bend": ["bend 50 m left", "bend 20 m right"],
    "straight": ["straight"],
    "temperature": ["temperature 30 degC"],
    "pressure": ["pressure 95 kPa"],
    "surface": ["surface all ice", "surface front_left dry_asphalt", "surface left c1 1.2 c2 23 c3 0.5",
                "surface rear c1 1 c2 20 c3 0.4 c4 0.002 c5 0.0002", "surface all c1 1 c2 2 c3 0 c5 1"],
    "cd": ["cd 0.3"],
    "frontal_area": ["frontal_area 2.2 m^2"],
    "mass": ["mass 1800 kg"],
    "trailer": ["trailer 500 kg"],
    "rolling_resistance": ["rolling_resistance 0.012", "rolling_resistance seed002_eq9"],
    "brake": ["brake rear_left 30 %", "brake front 0.5"],
    "road_profile": ['road profile "grades.csv"'],
    "control": ["control force", "control speed"],
}


def _setting(text: str):
    node = parse(f"step a:\n    set {text}\n").steps[0].body[0]
    assert isinstance(node, m.SetEnv)
    return node.setting


def _shape(obj):
    """A node with its source positions left out: what two parses of different texts share."""
    if isinstance(obj, Span):
        return None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return (type(obj),) + tuple(_shape(getattr(obj, f.name)) for f in dataclasses.fields(obj))
    if isinstance(obj, tuple):
        return tuple(_shape(x) for x in obj)
    return obj


def test_the_registry_names_the_settings_events_jsonl_has_always_named():
    assert set(SETTINGS) == {"wind", "grade", "bend", "straight", "temperature", "pressure", "surface", "cd",
                             "frontal_area", "mass", "trailer", "rolling_resistance", "brake", "road_profile",
                             "control"}
    assert set(SAMPLES) == set(SETTINGS)  # every setting is exercised below
    assert all(cls.what == what for what, cls in SETTINGS.items())


def test_every_setting_has_a_grammar_alternative_and_a_transformer_method():
    aliases = {rule.alias for rule in parser().rules if rule.origin.name == "setting"}
    assert aliases == {f"set_{what}" for what in SETTINGS}
    for alias in aliases:
        assert callable(getattr(ToModel, alias, None)), alias


@pytest.mark.parametrize("what, text", [(w, t) for w, texts in SAMPLES.items() for t in texts])
def test_a_setting_parses_to_its_class_and_its_text_parses_back(what, text):
    node = _setting(text)
    assert type(node) is SETTINGS[what] and node.what == what
    assert node.text() == text
    assert _shape(_setting(node.text())) == _shape(node)


@pytest.mark.parametrize("what, text", [(w, t) for w, texts in SAMPLES.items() for t in texts])
def test_no_lark_tree_or_token_survives_in_a_setting(what, text):
    def walk(obj):
        assert not isinstance(obj, (Tree, Token)), f"{text}: a lark {type(obj).__name__} {obj!r}"
        assert not isinstance(obj, str) or type(obj) is str
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            for f in dataclasses.fields(obj):
                walk(getattr(obj, f.name))
        elif isinstance(obj, tuple):
            for x in obj:
                walk(x)
    walk(parse(f"step a:\n    set {text}\n    when speed > 1 km/h then set {text}\n"))


def test_a_setting_keeps_its_statements_span():
    # the checker points at the whole statement, `when` included, as it always has
    seq = parse("step a:\n    set grade 2 %\n    when speed > 3 km/h then set cd 0.4\n")
    set_grade, when = seq.steps[0].body
    assert set_grade.setting.span == set_grade.span == Span(2, 5, 13)
    assert when.setting.span == when.span == Span(3, 5, 35)


def test_a_surface_of_several_parts_is_written_without_its_commas():
    # events.jsonl (and the pinned outputs) have always written it so; it is the one text that
    # does not parse back as it stands
    node = _setting("surface left ice, right dry_asphalt")
    assert node.text() == "surface left ice right dry_asphalt"
    assert _shape(_setting("surface left ice, right dry_asphalt")) == _shape(node)


def test_set_frontal_area_changes_the_area_the_road_load_uses(tmp_path):
    # (it once set an attribute the environment does not have, and aborted the run)
    text = ("road load physical\nstep cd:\n    shift neutral\n    {setup}\n    accelerate to 130 km/h\n"
            "    coastdown from 125 km/h to 55 km/h in bands of 10 km/h\n")
    sedan = ROOT / "vehicles" / "sedan_1600.toml"
    base = run(plan_from_text(text.format(setup="wait 1 s"), tmp_path, vehicle=sedan))
    wide = run(plan_from_text(text.format(setup="set frontal_area 4.1 m^2"), tmp_path, vehicle=sedan))
    assert "aborted" not in (base.verdict, wide.verdict), wide.reason  # (the band rule may fail: no matter)
    bands = [(b["t_measured_s"], w["t_measured_s"]) for b, w in
             zip(base.steps[0].coastdowns[0]["bands"], wide.steps[0].coastdowns[0]["bands"])]
    assert bands and all(w < b * 0.9 for b, w in bands)  # twice the area: far more drag in every band
