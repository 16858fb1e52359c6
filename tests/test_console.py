"""Issue 18: the operator's commands and what they do to a run (scheduler/console.py), each one an
event in events.jsonl and an entry of result.json; `maneuver ctl` on a running run.

In-process, the operator is a display observer that presses a key (Inbox.put) when the snapshot
shows a statement at a simulated time: the same inbox the live display's keys and the control
file feed, and a deterministic run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from maneuver.inbox import CONTROL_FILE, Command, Inbox, parse_line
from maneuver.plan import check_sequence
from maneuver.session import RunOptions, run_plan

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles" / "sedan_1600.toml"
SEQ = f'''sequence "touched"
vehicle "{VEH}"
step warm:
    shift neutral
    hold 60 km/h for 20 s
    check speed = 60 km/h +- 1 km/h during last 5 s
step cd:
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h
    check band_time within 5 %
step last:
    hold 30 km/h for 5 s
'''


def run_with(tmp_path: Path, script, text: str = SEQ, bench: str | None = None):
    """Run `text` with an operator who gives each (statement prefix, seconds into the step, command[=value])
    once the display shows it. -> (result, result.json, events)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "s.mnv").write_text(text)
    out = tmp_path / "o"
    inbox = Inbox(out / CONTROL_FILE, pace_waits=False)  # the scripted operator lives in simulated time
    todo = list(script)

    def operator(snap):
        for item in list(todo):
            prefix, t, cmd = item
            if snap.statement.startswith(prefix) and snap.step_elapsed_s >= t:
                name, _, value = cmd.partition("=")
                inbox.put(Command(name, f"test {name}", value, "key"))
                todo.remove(item)

    plan = check_sequence(tmp_path / "s.mnv", bench=bench)
    res = run_plan(plan, out, RunOptions(noise=False, inbox=inbox, publish_every_s=0.25), observer=operator)
    assert not todo, f"commands never given: {todo}"
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert not (out / CONTROL_FILE).exists()  # the control file goes with the run
    return res, json.loads((out / "result.json").read_text()), events


def operator_events(events):
    return [(e["command"], e["outcome"]) for e in events if e["event"] == "operator"]


def test_an_untouched_run_says_nothing_of_an_operator(tmp_path):
    res, result, events = run_with(tmp_path, [])
    assert res.verdict == "passed" and "operator" not in result
    assert not [e for e in events if e["event"] == "operator"]


def test_hold_and_resume_pause_the_steps_clock(tmp_path):
    base, _, _ = run_with(tmp_path / "a", [])
    res, result, events = run_with(tmp_path / "b", [("hold 60", 5.0, "hold"), ("hold 60", 13.0, "resume")])
    assert operator_events(events) == [("hold", "held at 18.0 km/h"), ("resume", "resumed")]
    held = events[[e["event"] for e in events].index("operator") + 1:]
    assert res.verdict == "passed" and result["verdict"] == "passed"
    # the hold (8 s) paused the step: it ends 8 s later, its check still judged on the held speed's end
    assert res.steps[0].end_s == pytest.approx(base.steps[0].end_s + 8.0, abs=0.05)
    assert res.steps[0].criteria[0].verdict == "passed"
    assert [(o["command"], o["step"], o["source"], o["reason"]) for o in result["operator"]] == [
        ("hold", "warm", "key", "test hold"), ("resume", "warm", "key", "test resume")]
    assert held  # and the run went on after it


def test_the_speed_while_held_is_set_by_hand_within_the_benchs_limits(tmp_path):
    res, result, events = run_with(tmp_path, [("hold 60", 20.0, "hold"), ("hold 60", 21.0, "faster"),
                                              ("hold 60", 30.0, "speed=900"), ("hold 60", 60.0, "speed=40"),
                                              ("hold 60", 80.0, "resume")])
    top = 200.0  # single_roller_2wd: the machine's speed limit
    assert operator_events(events)[1:4] == [("faster", "held speed 65.0 km/h"),
                                            ("speed", f"held speed {top:.1f} km/h (at most {top:g} km/h)"),
                                            ("speed", "held speed 40.0 km/h")]
    assert res.verdict == "passed"  # resumed, the hold statement took the car back to 60 km/h


def test_the_speed_set_by_hand_stays_below_the_sequences_speed_monitor(tmp_path):
    text = SEQ + "monitor:\n    speed < 140 km/h else stop\n"
    res, result, events = run_with(tmp_path, [("hold 60", 5.0, "hold"), ("hold 60", 6.0, "speed=900"),
                                              ("hold 60", 60.0, "resume")], text)
    assert operator_events(events)[1] == ("speed", "held speed 139.0 km/h (at most 139 km/h)")
    assert res.verdict == "passed"  # the monitor stayed active and never tripped


def test_manual_speed_without_a_hold_is_ignored(tmp_path):
    res, result, events = run_with(tmp_path, [("hold 60", 5.0, "speed=90"), ("hold 60", 6.0, "resume")])
    assert operator_events(events) == [("speed", "ignored: not held"), ("resume", "ignored: not held")]
    assert res.verdict == "passed" and len(result["operator"]) == 2  # an ignored command still touched it


def test_skip_ends_the_step_unjudged_and_the_run_goes_on(tmp_path):
    res, result, events = run_with(tmp_path, [("hold 60", 5.0, "skip")])
    warm = result["steps"][0]
    assert warm["verdict"] == "skipped" and warm["criteria"] == []
    assert warm["message"] == "line 5: hold 60 km/h for 20 s: skipped by the operator: test skip"
    assert [s["verdict"] for s in result["steps"][1:]] == ["passed", "passed"]
    assert operator_events(events) == [("skip", "step skipped")]


def test_repeat_discards_the_coastdown_and_runs_it_again(tmp_path):
    res, result, events = run_with(tmp_path, [("coastdown", 30.0, "repeat")])
    cd = result["steps"][1]
    assert cd["verdict"] == "passed" and len(cd["coastdowns"]) == 1 and cd["coastdowns"][0]["complete"]
    kinds = [e["event"] for e in events]
    i = kinds.index("discarded")
    assert events[i]["reason"] == "repeated by the operator: test repeat"
    assert events[i + 1]["text"].startswith("back to 129.") and events[i + 2]["text"].startswith("coastdown")
    assert cd["coastdowns"][0]["start_s"] > events[i]["t_s"]  # the one kept started after the discard


def test_a_coastdown_held_is_run_again(tmp_path):
    res, result, events = run_with(tmp_path, [("coastdown", 30.0, "hold"), ("coastdown", 33.0, "resume")])
    assert [e["reason"] for e in events if e["event"] == "discarded"] == [
        "held during the statement: its figures discarded, run again"]
    assert res.verdict == "passed" and len(result["steps"][1]["coastdowns"]) == 1


def test_repeat_outside_a_coastdown_or_cycle_is_ignored(tmp_path):
    res, result, events = run_with(tmp_path, [("hold 60", 5.0, "repeat")])
    assert operator_events(events) == [("repeat", "ignored: only a coastdown or a drive cycle is repeated")]


def test_abort_step_fails_the_step_and_the_run_goes_on(tmp_path):
    res, result, events = run_with(tmp_path, [("coastdown", 10.0, "abort-step")])
    cd = result["steps"][1]
    assert cd["verdict"] == "failed" and "aborted by the operator: test abort-step" in cd["message"]
    assert result["steps"][2]["verdict"] == "passed"
    assert result["verdict"] == "failed" and result["reason"] == f"step cd: {cd['message']}"
    assert [c["verdict"] for c in cd["criteria"]] == ["not evaluated"]


@pytest.mark.parametrize("command, reaction, how", [("abort", "stop", "rollers at rest (stop)"),
                                                    ("estop", "emergency", "rollers at rest (emergency)")])
def test_abort_and_estop_take_the_benchs_stop(tmp_path, command, reaction, how):
    res, result, events = run_with(tmp_path, [("coastdown", 10.0, command)])
    what = "aborted" if command == "abort" else "emergency stop"
    assert res.verdict == "aborted" and result["reason"] == f"{what} by the operator: test {command}"
    abort = next(e for e in events if e["event"] == "abort")
    assert abort["reaction"] == reaction
    assert [e["how"] for e in events if e["event"] == "safe_state"] == [how]
    assert result["steps"][1]["verdict"] == "aborted" and result["steps"][2]["verdict"] == "skipped"


def test_an_emergency_stop_during_the_controlled_stop_takes_the_emergency_ramp(tmp_path):
    res, result, events = run_with(tmp_path, [("coastdown", 10.0, "abort"), ("controlled stop", 0.0, "skip"),
                                              ("controlled stop", 0.0, "estop")])
    assert res.verdict == "aborted" and res.reason == "aborted by the operator: test abort"
    assert operator_events(events)[1:] == [("skip", "ignored: the run is stopping"),
                                           ("estop", "the emergency stop, during the controlled stop")]
    assert [e["how"] for e in events if e["event"] == "safe_state"] == ["rollers at rest (emergency)"]


def test_a_hold_longer_than_the_benchs_limit_takes_the_controlled_stop(tmp_path):
    bench = (ROOT / "src/maneuver/benches/single_roller_2wd.toml").read_text()
    assert "[safety]" not in bench
    (tmp_path / "b.toml").write_text(bench + "\n[safety]\noperator_hold_limit_s = 30\n")
    res, result, events = run_with(tmp_path, [("hold 60", 5.0, "hold")], bench=str(tmp_path / "b.toml"))
    assert res.verdict == "aborted" and res.reason == "held by the operator longer than the bench's limit of 30 s"
    assert result["steps"][0]["end_s"] == pytest.approx(35.0, abs=0.1)


def test_the_report_says_a_run_was_touched(tmp_path):
    from maneuver.report.html import html_report

    run_with(tmp_path, [("hold 60", 5.0, "skip")])
    page = html_report(tmp_path / "o")
    assert "Touched by the operator: 1 command." in page and "skip (key): step skipped; reason: test skip" in page


def test_the_control_file_takes_whole_lines_of_known_commands_only(tmp_path):
    assert parse_line('{"command": "hold", "reason": "tyre"}') == Command("hold", "tyre", "", "ctl", "")
    for bad in ("hold", "[]", '{"command": "rm -rf"}', '{"command": "hold", "reason": 3}', "{" * 10):
        assert parse_line(bad) is None
    inbox = Inbox(tmp_path / CONTROL_FILE)
    path = str(tmp_path / CONTROL_FILE)
    inbox.open()
    inbox.close()  # the watcher stopped: the test reads the file itself
    (tmp_path / CONTROL_FILE).write_text("")
    with open(path, "a") as f:
        f.write('{"command": "hold"}\nnonsense\n{"command": "res')
    assert [c.name for c in inbox.read_file(path)] == ["hold"]
    with open(path, "a") as f:
        f.write('ume"}\n')
    assert [c.name for c in inbox.read_file(path)] == ["resume"] and inbox.read_file(path) == []
    inbox.unread([Command("skip")])
    assert inbox.poll() == [Command("skip")] and inbox.poll() == []
    inbox.close()
    assert not (tmp_path / CONTROL_FILE).exists()


def _maneuver(*args, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "maneuver", *args], capture_output=True, text=True, env=env,
                          timeout=120, **kw)


def test_ctl_on_a_running_run(tmp_path):
    (tmp_path / "s.mnv").write_text(SEQ.replace("hold 60 km/h for 20 s", "hold 60 km/h for 600 s"))
    out = tmp_path / "o"
    assert "no run is running" in _maneuver("ctl", str(out), "hold").stderr
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                             "--realtime", "--no-tui"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        for _ in range(600):  # the run has started when its control file is there
            if (out / CONTROL_FILE).exists() and (out / "events.jsonl").exists():
                break
            time.sleep(0.05)
        hold = _maneuver("ctl", str(out), "hold", "--reason", "check the tyre")
        assert hold.returncode == 0 and "hold: held at" in hold.stdout, hold.stderr
        assert _maneuver("ctl", str(out), "hold").returncode == 1  # ignored: already held
        assert _maneuver("ctl", str(out), "speed").returncode == 2  # needs a value
        assert _maneuver("ctl", str(out), "resume").returncode == 0
        stop = _maneuver("ctl", str(out), "abort", "--reason", "end of the test")
        assert stop.returncode == 0 and "the controlled stop" in stop.stdout
        proc.wait(60)
    finally:
        proc.kill()
    assert proc.returncode == 2
    result = json.loads((out / "result.json").read_text())
    assert result["verdict"] == "aborted" and result["reason"] == "aborted by the operator: end of the test"
    assert [(o["command"], o["source"]) for o in result["operator"]] == [
        ("hold", "ctl"), ("hold", "ctl"), ("resume", "ctl"), ("abort", "ctl")]
    assert result["operator"][0]["reason"] == "check the tyre" and len(result["operator"][0]["id"]) == 12
    assert not (out / CONTROL_FILE).exists()
    assert "no run is running" in _maneuver("ctl", str(out), "resume").stderr
    assert "touched by the operator: 4 commands (hold, hold, resume, abort)" in proc.stdout.read()
