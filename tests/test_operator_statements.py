"""Issue 18 item 2: `note`, `prompt` and `confirm` (docs/console.md): checked, run with an operator
who answers, and in a batch without one (answered from the matrix, or failed with the reason)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from maneuver.cli import main
from maneuver.dsl.parser import parse
from maneuver.errors import SourceErrors
from maneuver.plan import check_model, check_sequence
from maneuver.report.html import html_report
from maneuver.session import RunOptions, run_plan

from test_console import VEH, run_with

ASKS = f'''sequence "asks"
vehicle "{VEH}"
step a:
    shift neutral
    note "new tyres fitted"
    hold 50 km/h for 3 s
    prompt "Connect the exhaust hose" timeout 60 s
    confirm "Tyre pressure set to 2.3 bar?" else {{otherwise}}
    prompt "Open the door" at standstill
step b:
    hold 30 km/h for 2 s
'''


def asks(otherwise="fail"):
    return ASKS.format(otherwise=otherwise)


def answered(*answers):
    """The operator answers each question, in order, a second after it shows."""
    return [(q, 1.0, f"answer={a}") for q, a in zip(("prompt \"Connect", "confirm", "prompt \"Open"), answers)]


def test_the_statements_parse_and_check(tmp_path):
    seq = parse(asks("stop"), tmp_path / "s.mnv")
    kinds = [type(n).__name__ for n in seq.steps[0].body]
    assert kinds == ["ShiftNeutral", "Note", "Hold", "Prompt", "Confirm", "Prompt"]
    prompt, confirm, door = seq.steps[0].body[3:]
    assert (prompt.text, prompt.standstill, prompt.timeout.value) == ("Connect the exhaust hose", False, 60.0)
    assert (confirm.otherwise, door.standstill) == ("stop", True)
    check_model(seq)
    bad = parse(f'sequence "x"\nvehicle "{VEH}"\nstep a:\n    note ""\n    prompt "go" timeout 0 s\n', tmp_path / "b.mnv")
    with pytest.raises(SourceErrors) as e:
        check_model(bad)
    text = str(e.value)
    assert "b.mnv:4:5: error: note needs a text for the operator" in text
    assert "a timeout must be greater than zero" in text


def test_an_operator_who_says_yes_lets_the_run_go_on(tmp_path):
    res, result, events = run_with(tmp_path, answered("yes", "yes", "yes"), asks())
    assert res.verdict == "passed", res.reason
    assert [e["text"] for e in events if e["event"] == "note"] == ["new tyres fitted"]
    questions = [e for e in events if e["event"] == "question"]
    assert [q["text"] for q in questions] == ["prompt: Connect the exhaust hose",
                                              "confirm: Tyre pressure set to 2.3 bar?", "prompt: Open the door"]
    answers = [e for e in events if e["event"] == "operator"]
    assert [a["outcome"] for a in answers] == ["answered yes"] * 3
    # the door is opened with the rollers at rest; the hose connected at the held speed
    rows = (tmp_path / "o" / "recording.csv").read_text().splitlines()
    head = rows[0].split(",")
    speed_at = {float(r.split(",")[0]): float(r.split(",")[head.index("speed_kmh")]) for r in rows[1:]}
    t_door = next(e["t_s"] for e in events if e["event"] == "step_end")  # the door prompt ends the step
    assert t_door > answers[2]["t_s"] + 5.0  # answered on the way down (7 s from 50 km/h at 2 m/s^2): done at rest
    assert speed_at[min(speed_at, key=lambda t: abs(t - t_door))] < 0.5
    t_hose = answers[0]["t_s"]
    assert speed_at[min(speed_at, key=lambda t: abs(t - t_hose))] == pytest.approx(50.0, abs=0.5)
    assert "new tyres fitted" in html_report(tmp_path / "o")


@pytest.mark.parametrize("otherwise, verdict, step_b", [("fail", "failed", "skipped"),
                                                         ("stop", "aborted", "skipped")])
def test_a_no_to_confirm_fails_the_step_or_stops_the_run(tmp_path, otherwise, verdict, step_b):
    res, result, events = run_with(tmp_path, answered("yes", "no"), asks(otherwise))
    assert res.verdict == verdict
    assert 'the operator answered no to "Tyre pressure set to 2.3 bar?"' in res.reason
    assert result["steps"][1]["verdict"] == step_b
    if otherwise == "stop":
        assert next(e for e in events if e["event"] == "abort")["reaction"] == "stop"


def test_a_prompt_without_an_answer_times_out(tmp_path):
    res, result, events = run_with(tmp_path, [], asks())
    assert res.verdict == "failed"
    assert result["steps"][0]["message"] == (
        'line 7: prompt "Connect the exhaust hose" timeout 60 s: no answer within 60 s')


def test_without_an_operator_a_question_fails_at_once_with_the_reason(tmp_path):
    (tmp_path / "s.mnv").write_text(asks())
    res = run_plan(check_sequence(tmp_path / "s.mnv"), None, RunOptions(noise=False))
    assert res.verdict == "failed"
    assert res.steps[0].message == ('line 7: prompt "Connect the exhaust hose" timeout 60 s: no operator to answer '
                                    '"Connect the exhaust hose" (a run without a console); give the answer in the '
                                    "matrix's answers")
    assert res.steps[0].end_s < 30.0  # it did not wait


def test_a_batch_answers_from_its_matrix_or_fails_saying_why(tmp_path):
    (tmp_path / "asks.mnv").write_text(asks())
    (tmp_path / "regress.toml").write_text('''name = "asks"
[[runs]]
sequences = ["asks.mnv"]
noise = false
answers = { "Connect the exhaust hose" = "yes", "Tyre pressure set to 2.3 bar?" = "yes", "Open the door" = "yes" }
''')
    assert main(["regress", str(tmp_path / "regress.toml"), "--out", str(tmp_path / "out"), "--workers", "1",
                 "--quiet"]) == 0
    run = json.loads((tmp_path / "out" / "batch.json").read_text())["runs"][0]
    assert run["verdict"] == "passed"
    assert ["Open the door", "yes"] in run["spec"]["answers"]
    # one answer missing: that question fails, with the reason, and the batch does not wait
    (tmp_path / "regress.toml").write_text((tmp_path / "regress.toml").read_text().replace(
        ', "Open the door" = "yes"', ""))
    assert main(["regress", str(tmp_path / "regress.toml"), "--out", str(tmp_path / "out2"), "--workers", "1",
                 "--quiet"]) == 1
    run = json.loads((tmp_path / "out2" / "batch.json").read_text())["runs"][0]
    assert run["verdict"] == "failed" and 'no operator to answer "Open the door"' in run["message"]
