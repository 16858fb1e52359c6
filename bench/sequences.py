"""Real-time factor of every shipped sequence on the virtual bench, at its own settings.

    python bench/sequences.py [NAME ...]

One run each, load-cell noise on; the recording and event log go to a temporary folder. Names
(file names without .mnv, e.g. `mu_split`) run those sequences only.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from maneuver.model.check import check_sequence
from maneuver.scheduler.runner import RunOptions, Runner

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    print("| sequence | bench | verdict | simulated s | wall s | x real time |")
    print("|---|---|---|---|---|---|")
    only = set(sys.argv[1:])
    for seq in sorted((ROOT / "sequences").glob("*.mnv")):
        if only and seq.stem not in only:
            continue
        plan = check_sequence(seq)
        with tempfile.TemporaryDirectory() as out:
            runner = Runner(plan, RunOptions(out_dir=Path(out), noise=True))
            t0 = time.perf_counter()
            res = runner.run()
            wall = time.perf_counter() - t0
        print(f"| {seq.stem} | {plan.bench_ref} | {res.verdict} | {res.duration_s:.0f} | {wall:.2f} | "
              f"{res.duration_s / wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
