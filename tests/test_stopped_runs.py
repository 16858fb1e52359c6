"""What a stopped run says (issue 17 item 6): a check whose window the stop cut short is "not
evaluated", with the reason, never "failed, actual 0"; the display says "stopping" during the
controlled stop; piped output is never wrapped to a width."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from maneuver.plan import check_sequence
from maneuver.session import RunOptions, run_plan

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles" / "sedan_1600.toml"
CUT = f'''sequence "cut short"
vehicle "{VEH}"
step hold:
    shift neutral
    accelerate to 60 km/h
    hold 60 km/h for 60 s
    check speed = 60 km/h +- 1 km/h during last 30 s
    check max speed < 70 km/h during first 5 s
step coastdown:
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h
    check band_time within 5 %
    check f2 within 10 % of target
monitor:
    time < 40 s else stop
'''


def test_checks_a_stop_cut_short_are_not_evaluated_with_the_reason(tmp_path):
    (tmp_path / "s.mnv").write_text(CUT)
    res = run_plan(check_sequence(tmp_path / "s.mnv"), tmp_path / "o", RunOptions(noise=False))
    assert res.verdict == "aborted" and res.reason.startswith("monitor: time < 40 s")
    last, first = res.steps[0].criteria
    assert last.verdict == "not evaluated" and last.actual is None
    assert last.message == f"not evaluated: the step ended before its window did ({res.reason})"
    # a window that was whole before the stop is judged as usual
    assert first.verdict == "passed" and first.actual is not None
    assert res.steps[1].verdict == "skipped" and not res.steps[1].criteria


def test_a_coastdown_cut_short_is_reported_and_its_checks_not_evaluated(tmp_path):
    # the step's timeout ends the coastdown half way: a failed statement cuts the step short too
    text = CUT.replace("time < 40 s else stop", "speed < 200 km/h else stop").replace(
        "hold 60 km/h for 60 s", "hold 60 km/h for 3 s").replace("during last 30 s", "during last 1 s").replace(
        "step coastdown:", "step coastdown timeout 60 s:")
    (tmp_path / "s.mnv").write_text(text)
    res = run_plan(check_sequence(tmp_path / "s.mnv"), tmp_path / "o", RunOptions(noise=False))
    assert res.verdict == "failed" and "the step's timeout ran out" in res.reason
    step = res.steps[1]
    assert [c.verdict for c in step.criteria] == ["not evaluated", "not evaluated"]
    assert all("coastdown 1 did" in c.message and "timeout ran out" in c.message for c in step.criteria)
    assert step.coastdowns and step.coastdowns[0]["complete"] is False  # the measurement itself is kept


def test_the_display_says_stopping_during_the_controlled_stop_then_aborted(tmp_path):
    (tmp_path / "s.mnv").write_text(CUT)
    states = []
    run_plan(check_sequence(tmp_path / "s.mnv"), None, RunOptions(noise=False, publish_every_s=0.1),
             observer=lambda snap: states.append((dict(snap.steps)["hold"], snap.statement)))
    kinds = [s for s, _ in states]
    i = kinds.index("stopping")
    assert "running" in kinds[:i] and kinds[-1] == "aborted" and states[-1][1] == "rollers at rest"
    assert all(k == "stopping" for k in kinds[i:-1]) and ("stopping", "controlled stop") in states


def test_piped_output_is_never_wrapped(tmp_path):
    out = tmp_path / ("a_long_folder_name_" * 6) / "run"
    (tmp_path / "s.mnv").write_text(CUT.replace("time < 40 s else stop", "speed < 200 km/h else stop")
                                    .replace("hold 60 km/h for 60 s", "hold 60 km/h for 31 s"))
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                           "--no-db"], capture_output=True, text=True, timeout=300)
    last = proc.stdout.rstrip().splitlines()[-1]
    assert last.startswith("verdict: ") and last.endswith(f"{out}/result.json"), proc.stdout[-800:]
    assert json.loads((out / "result.json").read_text())["verdict"] == "passed"


def test_a_stop_from_a_speed_no_bench_reaches_ends_and_says_the_rollers_are_not_at_rest(tmp_path, monkeypatch):
    """A model gone wrong (a review made one with a tyre law the checker now refuses) can leave a set
    speed far beyond the bench's: the controlled stop's ramp from there took for ever. It is bounded
    by the bench's top speed, and its event says where the rollers are, never "at rest" untruly."""
    from conftest import plan_from_text, run

    from maneuver.errors import RunAborted
    from maneuver.scheduler.runner import Runner

    def runaway(self, steps):
        self.modes.motor_to(1e30, 1.0)
        self.modes.motoring.v_cmd = 1e30  # the set speed gone beyond any bench
        raise RunAborted("a model gone wrong", self.sig.t_s, "stop")

    monkeypatch.setattr(Runner, "_steps", runaway)
    plan = plan_from_text("step s:\n    shift neutral\n    hold 50 km/h for 1 s\n", tmp_path)
    res = run(plan, out=tmp_path / "out")
    assert res.verdict == "aborted" and "a model gone wrong" in res.reason
    events = [json.loads(x) for x in (tmp_path / "out" / "events.jsonl").read_text().splitlines()]
    [how] = [e["how"] for e in events if e["event"] == "safe_state"]
    assert how.startswith("the rollers were not at rest at the end of the ") and "(speed " in how
