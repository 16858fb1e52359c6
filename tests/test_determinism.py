"""The same inputs and seed give the same bytes out."""

from __future__ import annotations

from conftest import ROOT
from maneuver.plan import check_sequence
from maneuver.report.result import write_result
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan


def _run(out, seed=7):
    plan = check_sequence(ROOT / "sequences" / "coastdown.mnv", seed=seed)
    res = run_plan(plan, out, RunOptions(noise=True))
    write_result(res, out)


def test_same_run_twice_gives_identical_outputs(tmp_path):
    _run(tmp_path / "a")
    _run(tmp_path / "b")
    for name in ("result.json", "recording.csv", "events.jsonl"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_another_seed_gives_another_noise(tmp_path):
    _run(tmp_path / "a", seed=7)
    _run(tmp_path / "b", seed=8)
    assert (tmp_path / "a" / "recording.csv").read_bytes() != (tmp_path / "b" / "recording.csv").read_bytes()
