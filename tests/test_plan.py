"""The checker's shape (maneuver/plan/): a rule for every statement and criterion, looked up by the
model node's type; it reads benches as data (model/benches.py)."""

from __future__ import annotations

import typing

import pytest

from maneuver.errors import SourceErrors
from maneuver.model import sequence as m
from maneuver.params.lab import Lab
from maneuver.plan import check_sequence
from maneuver.plan.rules import RULES, UNLOADED_OK
from maneuver.plan.rules.criteria import CRITERION_RULES

from conftest import ROOT

SRC = ROOT / "src" / "maneuver"


def test_every_statement_type_has_a_rule():
    statements = set(typing.get_args(m.Action)) | {m.Repeat, m.RepeatUntil}
    assert set(RULES) == statements
    assert UNLOADED_OK <= statements


def test_every_criterion_type_has_a_rule():
    assert set(CRITERION_RULES) == set(typing.get_args(m.Criterion))


# the checker's walls (it never imports the scheduler or a bench adapter): pyproject.toml's import-linter
# contracts, kept by tests/test_architecture.py


def test_an_unknown_bench_kind_is_reported_where_the_bench_is_named(tmp_path):
    bench = (SRC / "benches" / "single_roller_2wd.toml").read_text().replace('kind = "virtual"', 'kind = "warp"')
    (tmp_path / "warp.toml").write_text(bench)
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\nbench "warp.toml"\nstep a:\n    wait 1 s\n')
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq, lab=Lab(benches=(str(tmp_path),)))  # the lab's bench folder holds it
    assert f"{seq}:2:7: error: unknown bench kind 'warp'; known kinds: can, virtual, virtual_multi" in e.value.render()
