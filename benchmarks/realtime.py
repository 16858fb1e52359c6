"""Real-time factor and peak memory of a sequence on the virtual bench.

    python benchmarks/realtime.py [SEQUENCE] [--repeat N]

Three configurations: the default (10 ms control step, physics integrated at the same step), a
1 ms physics step under the default 10 ms control step (the bench's drive loop and the plant at
1 kHz, the road model, monitors and checks at 100 Hz), and everything at 1 ms. Each runs in a fresh
process, so the peak resident memory (ru_maxrss) is that run's alone. A bare Python loop of a 1-D
vehicle is timed first, as a reference for how fast this machine is at the moment (it varies). The real-time factor is simulated seconds per wall second of Runner.run() (parse, check and
imports excluded; the recording and event log are written to a temporary folder, as in a real run).
A hold of 5 min and of 2 h, on the single-axle bench and on the 4x4 one, shows whether memory grows
with run length.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_CHILD = textwrap.dedent("""
    import json, resource, sys, tempfile, time
    from pathlib import Path
    from maneuver.plan import check_sequence
    from maneuver.report.sinks import close_sinks, open_sinks
    from maneuver.scheduler.runner import RunOptions, Runner
    seq, step, phys, repeat = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
    best = 0.0
    for _ in range(repeat):
        plan = check_sequence(seq, timestep_s=step, physics_step_s=phys)
        with tempfile.TemporaryDirectory() as out:
            runner = Runner(plan, RunOptions(noise=True))
            sinks = open_sinks(plan, Path(out))
            t0 = time.perf_counter()
            res = runner.run(sinks)
            wall = time.perf_counter() - t0
            close_sinks(sinks)
        best = max(best, res.duration_s / wall)
    print(json.dumps({"sim_s": res.duration_s, "steps": runner.k, "rtf": best, "verdict": res.verdict,
                      "peak_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
""")


def bare_loop_steps_per_s(n: int = 2_000_000) -> float:
    """A 1-D vehicle in plain Python floats: v += (F - F0 - F2 v^2) / m dt."""
    import time

    v, dt, m = 30.0, 0.001, 1600.0
    t0 = time.perf_counter()
    for _ in range(n):
        v += (-142.0 - 0.37 * v * v) / m * dt
    return n / (time.perf_counter() - t0)


def hot_loop_state() -> str:
    """Whether the per-step modules run compiled (setup.py) or interpreted: the factor between them
    is about four for a driven run."""
    from maneuver import hot_loop

    n = sum(map(hot_loop.is_compiled, hot_loop.MODULES))
    return f"{n} of {len(hot_loop.MODULES)} modules compiled" + (" (stale: rebuild)" if hot_loop.stale() else "")


def measure(seq: Path, step: float, phys: float, repeat: int) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(seq), str(step), str(phys), str(repeat)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("sequence", nargs="?", default=str(ROOT / "sequences" / "coastdown.mnv"))
    ap.add_argument("--repeat", type=int, default=3, help="runs per configuration; the best is kept")
    args = ap.parse_args()
    seq = Path(args.sequence)
    print(f"sequence: {seq.relative_to(ROOT) if seq.is_relative_to(ROOT) else seq}")
    print(f"hot loop: {hot_loop_state()}")
    print(f"reference: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")
    print(f"{'control':>8} {'physics':>8} {'sim s':>8} {'ctl steps':>10} {'x real time':>12} {'us/phys step':>13} "
          f"{'peak MiB':>9} verdict")
    for step, phys in ((0.01, 0.01), (0.01, 0.001), (0.001, 0.001)):
        r = measure(seq, step, phys, args.repeat)
        us = 1e6 * phys / r["rtf"]
        print(f"{step * 1000:>6g}ms {phys * 1000:>6g}ms {r['sim_s']:>8.1f} {r['steps']:>10d} {r['rtf']:>12.0f} "
              f"{us:>13.2f} {r['peak_rss_MiB']:>9.1f} {r['verdict']}")
    with tempfile.TemporaryDirectory() as d:
        for what, head in (("the sedan, hold 80 km/h", f'vehicle "{ROOT}/vehicles/sedan_1600.toml"\n'),
                           ("the 4x4 bench, the SUV, hold 80 km/h",
                            f'vehicle "{ROOT}/vehicles/awd_suv_ev.toml"\nbench awd_4x4\nroad load physical\n')):
            print(f"memory against run length (1 ms physics step, {what}):")
            for minutes in (5, 120):
                p = Path(d) / f"hold_{minutes}.mnv"
                p.write_text(f"{head}step hold:\n    hold 80 km/h for {minutes} min\n")
                r = measure(p, 0.01, 0.001, 1)
                print(f"  {minutes:>4} min: {r['steps']:>9d} steps, peak {r['peak_rss_MiB']:.1f} MiB, "
                      f"{r['rtf']:.0f}x real time")


if __name__ == "__main__":
    main()
