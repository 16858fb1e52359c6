"""The checker's shape (maneuver/plan/): a rule for every statement and criterion, looked up by the
model node's type, and walls it keeps: it reads benches as data and never imports the bench adapters
or the scheduler."""

from __future__ import annotations

import ast
import typing
from pathlib import Path

import pytest

from maneuver.errors import SourceErrors
from maneuver.model import sequence as m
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


def _imports(path: Path) -> set[str]:
    """The modules a source file imports (absolute names; `from a import b` gives a and a.b)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: a relative import"
            out.add(node.module)
            out |= {f"{node.module}.{alias.name}" for alias in node.names}
    return out


def _below(name: str, rooms: tuple[str, ...]) -> bool:
    return any(name == r or name.startswith(r + ".") for r in rooms)


# room -> what it must not import
WALLS = {
    "plan": ("maneuver.bench", "maneuver.scheduler"),
    "settings": ("maneuver.plan", "maneuver.scheduler", "maneuver.bench"),
    "dsl": ("maneuver.plan", "maneuver.scheduler", "maneuver.bench"),
    "model": ("maneuver.plan", "maneuver.scheduler", "maneuver.bench", "maneuver.settings", "maneuver.dsl"),
}


@pytest.mark.parametrize("room", sorted(WALLS))
def test_the_checker_side_keeps_its_walls(room):
    files = sorted((SRC / room).rglob("*.py"))
    assert files
    for path in files:
        bad = sorted(name for name in _imports(path) if _below(name, WALLS[room]))
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


def test_the_wall_scan_sees_an_import():
    # the scan above is not vacuous: the runner does import the bench adapters
    assert "maneuver.bench" in _imports(SRC / "scheduler" / "runner.py")


def test_an_unknown_bench_kind_is_reported_where_the_bench_is_named(tmp_path):
    bench = (SRC / "benches" / "single_roller_2wd.toml").read_text().replace('kind = "virtual"', 'kind = "warp"')
    (tmp_path / "warp.toml").write_text(bench)
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\nbench "warp.toml"\nstep a:\n    wait 1 s\n')
    with pytest.raises(SourceErrors) as e:
        check_sequence(seq)
    assert f"{seq}:2:7: error: unknown bench kind 'warp'; known kinds: can, virtual, virtual_multi" in e.value.render()
