"""result.json is the last word (issue 15): a SIGTERM at any moment of a run's end, an output folder
that cannot be used, a second run into the same folder, a full disk.

The signals are real (the process sends SIGTERM to itself, through the kernel) at exact moments: a
small driver wraps one function of maneuver to send it on entry, then runs the command line. The
full disk is a real tmpfs mounted by the test where the machine lets it (else skipped, with the
reason); a file-size limit (RLIMIT_FSIZE) gives a real write error from the kernel everywhere.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from maneuver.record.verdicts import EXIT_CODES

ROOT = Path(__file__).resolve().parent.parent
SEQ = f'''sequence "short"
vehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"
step s:
    shift neutral
    accelerate to 40 km/h
    hold 40 km/h for 3 s
    check speed = 40 km/h +- 1 km/h during last 1 s
'''

# the driver: wrap TARGET (module:attribute[.method]) so that entering it (when WHEN holds) sends
# this process SIGTERM, then run `maneuver` with the given arguments
DRIVER = r'''
import importlib, os, signal, sys
target, when, argv = sys.argv[1], sys.argv[2], sys.argv[3:]
module, _, attr = target.partition(":")
owner = importlib.import_module(module)
names = attr.split(".")
for n in names[:-1]:
    owner = getattr(owner, n)
original = getattr(owner, names[-1])
sent = []
def wrapped(*a, **kw):
    if not sent and eval(when, {"a": a, "kw": kw}):
        sent.append(1)
        # to this thread (raise(3)): sent to the process, another thread (numpy's BLAS) may take it
        # and Python would handle it some moments later, at a moment this test did not choose
        # (stopping.held copes with both; a test must name its moment)
        signal.raise_signal(signal.SIGTERM)
    return original(*a, **kw)
setattr(owner, names[-1], wrapped)
from maneuver.cli import main
sys.exit(main(argv))
'''

MOMENTS = {
    # the last step has ended: the final controlled stop begins
    "final_stop": ("maneuver.scheduler.runner:Runner._controlled_stop", "True"),
    # in the middle of the final controlled stop
    "during_stop": ("maneuver.scheduler.runner:Runner.tick", "a[0].stopping and a[0].k % 50 == 0"),
    # the run_end event is being written
    "run_end": ("maneuver.report.sinks:GuardedEvents.emit", "a[2] == 'run_end'"),
    # between the run's end and result.json
    "before_result": ("maneuver.session:write_result", "True"),
    # while report.html is written
    "reports": ("maneuver.report.html:html_report", "True"),
}


def _check_complete(out: Path) -> dict:
    result = json.loads((out / "result.json").read_text())
    rows = (out / "recording.csv").read_text()
    assert rows.endswith("\n")
    lines = rows.splitlines()
    assert len({line.count(",") for line in lines}) == 1 and len(lines) - 1 == result["files"]["recording_rows"]
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert events[0]["event"] == "run_start" and events[-1]["event"] == "run_end"
    assert events[-1]["verdict"] == result["verdict"]
    assert not (out / "result.json.tmp").exists() and not (out / ".maneuver.lock").exists()
    return result


@pytest.mark.parametrize("moment", list(MOMENTS))
def test_a_sigterm_at_the_end_of_a_run_leaves_its_result_and_a_consistent_exit_code(tmp_path, moment):
    (tmp_path / "s.mnv").write_text(SEQ)
    out = tmp_path / "out"
    target, when = MOMENTS[moment]
    proc = subprocess.run([sys.executable, "-c", DRIVER, target, when, "run", str(tmp_path / "s.mnv"), "--out",
                           str(out), "--quiet", "--junit", "--mdf", "--no-db"],
                          capture_output=True, text=True, timeout=300)
    assert "Traceback" not in proc.stderr
    result = _check_complete(out)
    # every step had run: the signal came after them, so the run passed, and says so
    assert result["verdict"] == "passed", result["reason"]
    assert proc.returncode == EXIT_CODES[result["verdict"]] == 0, proc.stderr
    reports = json.loads((out / "reports.json").read_text())["reports"]
    if moment == "reports":  # the report under way is finished; the ones after it are not begun
        assert reports["report.html"] == "written" and (out / "report.html").is_file()
        assert reports["junit.xml"] == reports["recording.mf4"] == "not written: interrupted by SIGTERM"
        assert not (out / "junit.xml").exists() and "junit.xml not written: interrupted by SIGTERM" in proc.stderr
    else:  # a stop asked for during the run's end: the optional reports are left out, and that is said
        assert set(reports.values()) == {"not written: interrupted by SIGTERM"}


def test_a_sigterm_during_a_step_aborts_it_and_still_leaves_everything(tmp_path):
    (tmp_path / "s.mnv").write_text(SEQ)
    out = tmp_path / "out"
    # (the statement's update, each control step: the steps themselves run compiled, scheduler/tick.py)
    proc = subprocess.run([sys.executable, "-c", DRIVER, "maneuver.scheduler.actions.motion:Accelerate.update",
                           "a[1].sig.t_s >= 2.0", "run", str(tmp_path / "s.mnv"), "--out", str(out), "--quiet", "--no-db"],
                          capture_output=True, text=True, timeout=300)
    result = _check_complete(out)
    assert result["verdict"] == "aborted" and result["reason"] == "interrupted by SIGTERM"
    assert result["steps"][0]["verdict"] == "aborted"
    assert proc.returncode == EXIT_CODES["aborted"] == 2


def _run(tmp_path: Path, out: Path, *extra, preexec=None) -> subprocess.CompletedProcess:
    (tmp_path / "s.mnv").write_text(SEQ)
    return subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                           "--quiet", "--no-db", *extra], capture_output=True, text=True, timeout=300,
                          preexec_fn=preexec)


def test_an_out_that_is_a_file_or_goes_through_one_is_refused_before_anything_moves(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    for out, says in ((blocker, "not a folder"), (blocker / "sub", "cannot make the output folder")):
        proc = _run(tmp_path, out)
        assert proc.returncode == 2 and f"{out}: " in proc.stderr and says in proc.stderr, proc.stderr
        assert "complete" not in proc.stderr and "Traceback" not in proc.stderr
    assert blocker.read_text() == "not a folder\n"


def test_an_earlier_runs_files_are_removed_and_nothing_else(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for stale in ("plot_speed_kmh.png", "recording.mf4", "junit.xml", "report.html"):
        (out / stale).write_text("from an earlier run")
    (out / "notes.txt").write_text("the engineer's own")
    assert _run(tmp_path, out).returncode == 0
    assert not (out / "plot_speed_kmh.png").exists() and not (out / "recording.mf4").exists()
    assert not (out / "junit.xml").exists()  # not asked for this time: not an old one either
    assert (out / "report.html").read_text() != "from an earlier run"
    assert (out / "notes.txt").read_text() == "the engineer's own"


def test_a_second_run_into_the_same_folder_is_refused_while_the_first_runs(tmp_path):
    out = tmp_path / "out"
    # paced and far longer than the test: the first run is still running when the second is refused,
    # however loaded the machine; a SIGTERM ends it after (its late steps only warn, for the same reason)
    (tmp_path / "s.mnv").write_text(SEQ.replace("hold 40 km/h for 3 s", "hold 40 km/h for 3600 s"))
    first = subprocess.Popen([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                              "--quiet", "--no-db", "--realtime", "--overrun", "warn"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / ".maneuver.lock").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        second = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                                 "--quiet", "--no-db"], capture_output=True, text=True, timeout=300)
        assert second.returncode == 2, second.stderr
        assert f"{out}: another run is writing into this folder (process {first.pid})" in second.stderr
    finally:
        first.send_signal(signal.SIGTERM)
        stdout, stderr = first.communicate(timeout=120)
    assert first.returncode == 2, stderr  # stopped by the test, untouched by the second run
    result = _check_complete(out)
    assert result["verdict"] == "aborted" and result["reason"] == "interrupted by SIGTERM"


def _limit_file_size(limit: int):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_file_that_cannot_be_written_stops_the_run_safely_and_says_which(tmp_path):
    out = tmp_path / "out"
    text = SEQ.replace("hold 40 km/h for 3 s", "hold 40 km/h for 120 s")  # a recording of about 130 KB
    (tmp_path / "s.mnv").write_text(text)
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                           "--quiet", "--no-db"], capture_output=True, text=True, timeout=300,
                          preexec_fn=_limit_file_size(60_000))
    result = json.loads((out / "result.json").read_text())
    assert result["verdict"] == "aborted" and proc.returncode == 2
    assert result["reason"].startswith("recording.csv could not be written: File too large")
    assert result["files"]["not_written"] == [result["reason"]]
    assert (out / "recording.csv").read_bytes().endswith(b"\n")  # whole rows only
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert events[-1]["event"] == "run_end"  # the controlled stop still ran
    assert any(e["event"] == "safe_state" for e in events)
    assert "Traceback" not in proc.stderr


@pytest.fixture
def small_disk(tmp_path):
    """A real 96 KiB tmpfs (needs the right to mount, as root on this machine)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=96k", "tmpfs", str(mount)], capture_output=True,
                          text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {proc.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


def test_a_full_disk_is_an_error_that_names_the_file_and_claims_nothing(tmp_path, small_disk):
    out = small_disk / "out"
    text = SEQ.replace("hold 40 km/h for 3 s", "hold 40 km/h for 300 s")  # far more than 96 KiB
    (tmp_path / "s.mnv").write_text(text)
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                           "--quiet", "--no-db"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "complete" not in proc.stderr
    assert (out / "recording.csv").read_bytes().endswith(b"\n")
    if (out / "result.json").exists():  # room enough once the recording stopped: it says what is missing
        result = json.loads((out / "result.json").read_text())
        assert result["verdict"] == "aborted" and "No space left on device" in result["reason"]
        assert "recording.csv could not be written" in result["files"]["not_written"][0]
    else:  # no room even for it: the error says so, and names it
        assert f"{out / 'result.json'}: cannot write the run's result: No space left on device" in proc.stderr
    assert not (out / "result.json.tmp").exists()


def test_a_read_only_destination_is_refused_before_anything_moves(tmp_path, small_disk):
    subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    out = small_disk / "out"
    proc = _run(tmp_path, out)
    assert proc.returncode == 2 and f"{out}: cannot make the output folder: Read-only file system" in proc.stderr
    assert not os.path.exists(out)


def test_a_batch_stopped_after_its_last_result_is_aborted_and_says_the_baseline_was_skipped(tmp_path):
    """The last run's result is in when SIGTERM arrives: every run passed, but the batch did not do
    all it was asked (compare with or write its baseline), so it exits 2 and says what it left."""
    (tmp_path / "a.mnv").write_text(SEQ)
    (tmp_path / "b.mnv").write_text(SEQ.replace("hold 40 km/h for 3 s", "hold 40 km/h for 4 s"))
    out, base = tmp_path / "batch", tmp_path / "base"
    # key_figures is read for each result as it comes back: the second call is the last run's
    when = "__import__('builtins').__dict__.setdefault('_calls', []).append(1) or len(__import__('builtins')._calls) == 2"
    proc = subprocess.run([sys.executable, "-c", DRIVER, "maneuver.regress.batch:key_figures", when, "regress",
                           str(tmp_path / "a.mnv"), str(tmp_path / "b.mnv"), "--out", str(out), "--workers", "1",
                           "--baseline", str(base), "--update-baseline", "--quiet", "--no-db"],
                          capture_output=True, text=True, timeout=300)
    batch = json.loads((out / "batch.json").read_text())
    assert [r["verdict"] for r in batch["runs"]] == ["passed", "passed"]
    assert batch["interrupted"] == "interrupted by SIGTERM" and batch["verdict"] == "aborted"
    assert proc.returncode == EXIT_CODES["aborted"] == 2, proc.stderr
    assert "neither compared nor written" in batch["baseline"]["skipped"]
    assert not (base / "baseline.json").exists()
    assert "baseline: the batch was interrupted by SIGTERM" in (out / "summary.txt").read_text()


def test_a_sigterm_to_the_process_as_the_last_result_comes_in_never_loses_batch_json(tmp_path):
    """Sent to the process, not to a thread (as `kill` and a CI job's cancel send it), the signal may be
    taken by another thread (numpy's BLAS), and Python then handles it some moments later: before
    stopping.held took that into account, it could land while batch.json was being made, and the batch
    lost it (about three times in five here). Six times: batch.json is there and the exit code agrees."""
    (tmp_path / "a.mnv").write_text(SEQ)
    (tmp_path / "b.mnv").write_text(SEQ.replace("hold 40 km/h for 3 s", "hold 40 km/h for 4 s"))
    driver = DRIVER.replace("signal.raise_signal(signal.SIGTERM)", "os.kill(os.getpid(), signal.SIGTERM)")
    assert driver != DRIVER
    when = "__import__('builtins').__dict__.setdefault('_calls', []).append(1) or len(__import__('builtins')._calls) == 2"
    for i in range(6):
        out = tmp_path / f"batch{i}"
        proc = subprocess.run([sys.executable, "-c", driver, "maneuver.regress.batch:key_figures", when, "regress",
                               str(tmp_path / "a.mnv"), str(tmp_path / "b.mnv"), "--out", str(out), "--workers", "1",
                               "--quiet", "--no-db"], capture_output=True, text=True, timeout=300)
        batch = json.loads((out / "batch.json").read_text())
        assert [r["verdict"] for r in batch["runs"]] == ["passed", "passed"]
        assert proc.returncode == EXIT_CODES[batch["verdict"]], (batch["verdict"], proc.returncode, proc.stderr)
