"""Issue 7 (in part): the live display renders the runner's snapshots of every kind of step."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from rich.console import Console

from maneuver.plan import check_sequence
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
from maneuver.tui import Dashboard

ROOT = Path(__file__).resolve().parent.parent


def render(dashboard) -> str:
    console = Console(record=True, width=140, color_system=None, file=open("/dev/null", "w"))
    console.print(dashboard)
    return console.export_text()


@pytest.mark.parametrize("name, step, expect", [
    ("coastdown", "coastdowns", ["warm_up", "coastdowns", "band_time within 5 % above 55 km/h", "km/h"]),
    ("warmup_hwfet", "warm_up", ["warm_up", "drive cycle HWFET repeat 2", "rmsse < 0.8 km/h", "rpm"]),
    ("mu_split", "launch", ["set_road", "launch", "roller km/h", "slip", "FL", "RR"]),
    ("calibrate_bench", "mode_2_stationary_points", ["mode_1_constant_force", "calibrate losses at speeds"]),
])
def test_the_dashboard_renders_each_kind_of_step(name, step, expect):
    plan = check_sequence(ROOT / "sequences" / f"{name}.mnv")
    board = Dashboard(plan.sequence.name, plan.bench.name)
    seen = {}

    def observe(snap):
        board.observe(snap)
        if snap.step == step and "mid" not in seen and snap.step_elapsed_s > 1.0:
            seen["mid"] = render(board)  # while the step runs

    run_plan(plan, None, RunOptions(publish_every_s=0.5), observer=observe)
    mid, end = seen["mid"], render(board)
    assert plan.sequence.name in mid and "running" in mid and step in mid
    for text in expect:
        assert text in mid + end, text
    assert "passed" in end and "running" not in end.split("criteria decided")[0]
    assert "x real time" in end


def test_the_chart_draws_the_target_band_when_driving():
    plan = check_sequence(ROOT / "sequences" / "warmup_hwfet.mnv")
    board = Dashboard(plan.sequence.name, plan.bench.name)
    run_plan(plan, None, RunOptions(publish_every_s=0.5), observer=board.observe)
    text = render(board)
    assert "●" in text and "─" in text and "░" in text


def test_plain_lines_for_a_pipe(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(ROOT / "sequences" / "coastdown.mnv"),
                           "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[:4] == ["t =      0.00 s  step warm_up started", "t =    322.18 s  step warm_up passed",
                         "t =    322.18 s  step coastdowns started", "t =   1056.17 s  step coastdowns passed"]


def test_the_dashboard_on_a_terminal_does_not_get_in_the_way(tmp_path):
    # a real pseudo-terminal (script(1)): the live display draws, the run passes, the summary follows
    proc = subprocess.run(["script", "-qec", f"{sys.executable} -m maneuver run {ROOT / 'sequences' / 'coastdown.mnv'} "
                           f"--out {tmp_path / 'o'}", "/dev/null"], capture_output=True, text=True, timeout=300,
                          env={"PATH": "/usr/bin:/bin", "TERM": "xterm", "COLUMNS": "140", "LINES": "50",
                               "XDG_DATA_HOME": os.environ["XDG_DATA_HOME"]})  # the tests' results database
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert "criteria decided" in proc.stdout and "verdict: passed" in proc.stdout
