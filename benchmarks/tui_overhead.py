"""What the live display costs a run (docs/performance.md, docs/reports.md).

    python benchmarks/tui_overhead.py

The shipped coastdown, best of 3, without an observer and with the dashboard drawn by rich's Live
at 4 Hz into a terminal console that writes to /dev/null (snapshots every 0.25 s of run time, as
`maneuver run` publishes them on a paced run; 1 s otherwise).
"""

from __future__ import annotations

import time
from pathlib import Path

from rich.console import Console
from rich.live import Live

from maneuver.plan import check_sequence
from maneuver.record.sinks import Sinks
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.tui import Dashboard

ROOT = Path(__file__).resolve().parent.parent


def best(make_options, live: bool) -> float:
    plan = check_sequence(ROOT / "sequences" / "coastdown.mnv")
    times = []
    for _ in range(3):
        board = Dashboard(plan.sequence.name, plan.bench.name)
        options, sinks = make_options(board)
        runner = Runner(plan, options)
        t0 = time.perf_counter()
        if live:
            console = Console(file=open("/dev/null", "w"), force_terminal=True, width=140)
            with Live(board, console=console, refresh_per_second=4):
                runner.run(sinks)
        else:
            runner.run(sinks)
        times.append(time.perf_counter() - t0)
    return min(times)


if __name__ == "__main__":
    plain = best(lambda b: (RunOptions(), Sinks()), False)
    for every in (1.0, 0.25):
        tui = best(lambda b, e=every: (RunOptions(publish_every_s=e), Sinks(observer=b.observe)), True)
        print(f"coastdown (1058 s simulated): without display {plain:.3f} s, with the live dashboard "
              f"(snapshots every {every:g} s) {tui:.3f} s: {100 * (tui - plain) / plain:+.1f} %")
