"""One run from a checked plan to a complete output folder: the folder made, locked and cleared, its
sinks opened, the run, and its result.json written atomically, with what the run measured for
later runs (calibration.toml).

The one place where the runner (maneuver.scheduler) and the run folder's files (maneuver.report)
meet; `maneuver run`, a batch's worker, the benchmarks and the tests go through it. From the start
of the run to the last byte of result.json, Ctrl-C and SIGTERM only ask (maneuver/stopping.py): the
run takes its controlled stop at the next control step, and result.json is always written.
"""

from __future__ import annotations

from contextlib import contextmanager, nullcontext
from pathlib import Path

from maneuver.procedures.calibration import to_toml as calibration_toml
from maneuver.record.results import RunResult
from maneuver.report.folder import RunFolder
from maneuver.report.result import write_result
from maneuver.report.sinks import close_sinks, open_sinks
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.stopping import STOP

__all__ = ["RunOptions", "run_plan", "write_calibration"]  # RunOptions: the run's settings, for callers


def run_plan(plan, out_dir: Path | None = None, options: RunOptions | None = None, observer=None,
             bench=None, live=None) -> RunResult:
    """Run `plan` into `out_dir` (or without files: None). `live`, if given, is a context manager the
    run goes on inside (a live display). Raises ManeuverError before the bench moves if the folder
    cannot be used, and after the run if result.json cannot be written."""
    runner = Runner(plan, options, bench)  # a plan the bench refuses leaves no files
    folder = RunFolder(out_dir) if out_dir is not None else nullcontext()
    inbox = runner.options.inbox
    with folder, STOP.polled(), _control_file(inbox):
        sinks = open_sinks(plan, out_dir, observer)
        try:
            with live if live is not None else nullcontext():
                result = runner.run(sinks)
        finally:
            not_written = close_sinks(sinks)
        if not_written:  # the record is not complete: the run cannot have passed
            result.not_written = not_written
            if result.verdict != "aborted":
                result.verdict, result.reason = "aborted", not_written[0]
        if out_dir is not None:
            write_result(result, out_dir)
            write_calibration(result, out_dir)
    return result


@contextmanager
def _control_file(inbox):
    """The operator's control file (maneuver/inbox.py) in the locked folder, for the run's length."""
    if inbox is None:
        yield
        return
    inbox.open()
    try:
        yield
    finally:
        inbox.close()


def write_calibration(result: RunResult, out_dir: Path) -> None:
    """The last calibration measured, as a file a later run names (procedures/calibration.py)."""
    if result.calibrations:
        (out_dir / "calibration.toml").write_text(
            calibration_toml(result.calibrations[-1], result.plan.bench.name), encoding="utf-8")
