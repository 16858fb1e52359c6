"""One run from a checked plan to a complete output folder: its sinks opened, the run, and its
result.json written (atomically) with what the run measured for later runs (calibration.toml).

The one place where the runner (maneuver.scheduler) and the run folder's files (maneuver.report)
meet; `maneuver run`, a batch's worker, the benchmarks and the tests go through it.
"""

from __future__ import annotations

from pathlib import Path

from maneuver.procedures.calibration import to_toml as calibration_toml
from maneuver.record.results import RunResult
from maneuver.report.result import write_result
from maneuver.report.sinks import close_sinks, open_sinks
from maneuver.scheduler.runner import RunOptions, Runner

__all__ = ["RunOptions", "run_plan", "write_calibration"]  # RunOptions: the run's settings, for callers


def run_plan(plan, out_dir: Path | None = None, options: RunOptions | None = None, observer=None,
             bench=None, live=None) -> RunResult:
    """Run `plan` (into `out_dir`, or without files when None). `live`, if given, is a context
    manager the run goes on inside (a live display)."""
    runner = Runner(plan, options, bench)  # a plan the bench refuses leaves no files
    sinks = open_sinks(plan, out_dir, observer)
    try:
        if live is None:
            result = runner.run(sinks)
        else:
            with live:
                result = runner.run(sinks)
    finally:
        close_sinks(sinks)
    if out_dir is not None:
        write_result(result, out_dir)
        write_calibration(result, out_dir)
    return result


def write_calibration(result: RunResult, out_dir: Path) -> None:
    """The last calibration measured, as a file a later run names (procedures/calibration.py)."""
    if result.calibrations:
        (out_dir / "calibration.toml").write_text(
            calibration_toml(result.calibrations[-1], result.plan.bench.name), encoding="utf-8")
