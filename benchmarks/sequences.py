"""Real-time factor of every shipped sequence on the virtual bench, at its own settings.

    python benchmarks/sequences.py [NAME ...]

Each sequence runs twice, load-cell noise on: at its own steps, and with a 1 ms physics step under
its control step (issue 8's target: 1000x real time). The recording and event log go to a
temporary folder. Names (file names without .mnv, e.g. `mu_split`) run those sequences only.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from maneuver.plan import check_sequence
from maneuver.report.sinks import close_sinks, open_sinks
from maneuver.scheduler.runner import RunOptions, Runner

ROOT = Path(__file__).resolve().parent.parent


def timed(seq: Path, **steps):
    plan = check_sequence(seq, **steps)
    with tempfile.TemporaryDirectory() as out:
        runner = Runner(plan, RunOptions(noise=True))
        sinks = open_sinks(plan, Path(out))
        t0 = time.perf_counter()
        res = runner.run(sinks)
        wall = time.perf_counter() - t0
        close_sinks(sinks)
        return plan, res, wall


def main() -> None:
    from realtime import hot_loop_state  # benchmarks/realtime.py

    print(f"hot loop: {hot_loop_state()}\n")
    print("| sequence | bench | verdict | simulated s | wall s | x real time | x real time, 1 ms physics |")
    print("|---|---|---|---|---|---|---|")
    only = set(sys.argv[1:])
    for seq in sorted((ROOT / "sequences").glob("*.mnv")):
        if only and seq.stem not in only:
            continue
        plan, res, wall = timed(seq)
        _, res1, wall1 = timed(seq, physics_step_s=0.001)
        print(f"| {seq.stem} | {plan.bench_ref} | {res.verdict} | {res.duration_s:.0f} | {wall:.2f} | "
              f"{res.duration_s / wall:.0f} | {res1.duration_s / wall1:.0f} ({res1.verdict}) |", flush=True)


if __name__ == "__main__":
    main()
