"""Where a control step's time goes: the bench and road model (the control mode's step) against the
runner's own work (signals, monitors, checks, statements, the recording), and the real-time factor.

    python benchmarks/per_step.py [--repeat N] [SEQUENCE:CONTROL:PHYSICS ...]

Default cases: mu_split and cornering (4x4 bench) at a 10 ms control and 1 ms physics step, the
coastdown there too, and the warm-up (warmup_hwfet) with both steps at 1 ms. Each case runs N times
(best kept) in this process after one warm-up run, load-cell noise on, the recording and event log to
a temporary folder; the real-time factor is simulated seconds per second of Runner.run(), by the wall
clock and by this process's CPU time (on a shared machine the CPU time is the steadier one). The
split times the mode's `step` with process_time around it (its own cost, about a microsecond a step,
measured and taken off). A bare Python loop of a 1-D vehicle is timed first as the machine reference.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASES = ("mu_split:10:1", "cornering:10:1", "coastdown:10:1", "warmup_hwfet:1:1")


def bare_loop_steps_per_s(n: int = 2_000_000) -> float:
    """A 1-D vehicle in plain Python floats: v += (F - F0 - F2 v^2) / m dt (CPU time)."""
    v, dt, m = 30.0, 0.001, 1600.0
    t0 = time.process_time()
    for _ in range(n):
        v += (-142.0 - 0.37 * v * v) / m * dt
    return n / (time.process_time() - t0)


class ModeClock:
    """process_time spent in the control modes' `step` (bench, road model, per-wheel signals)."""

    def __init__(self):
        from maneuver.scheduler import modes

        self.total = 0.0
        for cls in (modes.Motoring, modes.RoadSpeedControl, modes.RoadForceControl, modes.ConstantBrake,
                    modes.PerWheelRoad):
            cls.step = self._timed(cls.step)
        t0 = time.process_time()
        for _ in range(100_000):
            time.process_time()
        self.overhead = (time.process_time() - t0) / 100_000  # one reading; two wrap each step

    def _timed(self, step):
        def timed(mode, a_prev):
            t0 = time.process_time()
            out = step(mode, a_prev)
            self.total += time.process_time() - t0
            return out
        return timed


def run_case(seq: Path, dt: float, h: float, repeat: int, clock: ModeClock) -> dict:
    from maneuver.plan import check_sequence
    from maneuver.report.sinks import close_sinks, open_sinks
    from maneuver.scheduler.runner import RunOptions, Runner

    best = None
    for i in range(repeat + 1):  # the first run imports what the run needs: not counted
        plan = check_sequence(seq, timestep_s=dt, physics_step_s=h)
        with tempfile.TemporaryDirectory() as out:
            runner = Runner(plan, RunOptions(noise=True))
            sinks = open_sinks(plan, Path(out))
            clock.total = 0.0
            w0, c0 = time.perf_counter(), time.process_time()
            res = runner.run(sinks)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            close_sinks(sinks)
        mode = clock.total - runner.k * 2 * clock.overhead
        r = {"sim_s": res.duration_s, "steps": runner.k, "wall": wall, "cpu": cpu, "mode": mode,
             "verdict": res.verdict}
        if i and (best is None or cpu < best["cpu"]):
            best = r
    return best


def main() -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from realtime import hot_loop_state  # benchmarks/realtime.py

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", default=list(CASES), help="NAME:CONTROL_MS:PHYSICS_MS")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(f"hot loop: {hot_loop_state()}")
    print(f"reference: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s (CPU)")
    clock = ModeClock()
    print("| sequence | control / physics | x real time (wall) | x real time (CPU) | us / control step (CPU) "
          "| of which the mode's step | the runner's own | verdict |")
    print("|---|---|---|---|---|---|---|---|")
    for case in a.cases:
        name, dt_ms, h_ms = case.split(":")
        r = run_case(ROOT / "sequences" / f"{name}.mnv", float(dt_ms) / 1000, float(h_ms) / 1000, a.repeat, clock)
        us, us_mode = 1e6 * r["cpu"] / r["steps"], 1e6 * r["mode"] / r["steps"]
        print(f"| {name} | {dt_ms} ms / {h_ms} ms | {r['sim_s'] / r['wall']:.0f} | {r['sim_s'] / r['cpu']:.0f} | "
              f"{us:.1f} | {us_mode:.1f} | {us - us_mode:.1f} | {r['verdict']} |", flush=True)


if __name__ == "__main__":
    main()
