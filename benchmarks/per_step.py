"""Where a control step's time goes: the bench and road model (the control mode's step) against the
runner's own work (signals, monitors, checks, statements, the recording), and the real-time factor.

    python benchmarks/per_step.py [--repeat N] [SEQUENCE:CONTROL:PHYSICS ...]

Default cases: mu_split and cornering (4x4 bench) at a 10 ms control and 1 ms physics step, the
coastdown there too, and the warm-up (warmup_hwfet) with both steps at 1 ms. Each case runs N times
(best kept) in this process after one warm-up run, load-cell noise on, the recording and event log to
a temporary folder; the real-time factor is simulated seconds per second of Runner.run(), by the wall
clock and by this process's CPU time (on a shared machine the CPU time is the steadier one). The
split comes from one more run with the mode's `step` timed (perf_counter around it, its reading's cost
taken off): the mode's time a step there, the runner's own the rest of the plain runs' time a step; the
same run times each row the recorder writes (recording.csv, part of the runner's own). A bare Python
loop of a 1-D vehicle is timed first as the machine reference.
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
    """The time spent in the control modes' `step` (bench, road model, per-wheel signals), by
    perf_counter around each call, while installed: only in a run of its own, since the wrapper costs
    its call and two clock reads a step (process_time would cost two system calls, about 2 us a step
    on this VM: what this benchmark's figures before 2026-12-24 carried in their real-time factor).
    Installed, the mode the runner reads (`Modes.mode`) is a timed one wrapping the mode selected: a
    subclass of modes.Mode, so the compiled control step calls it as it would the mode."""

    def __init__(self):
        t0 = time.perf_counter()
        for _ in range(100_000):
            time.perf_counter()
        self.overhead = (time.perf_counter() - t0) / 100_000  # one reading; the step's own time has one
        self.total = 0.0

    def install(self) -> None:
        from maneuver.scheduler import modes

        self.total = 0.0
        clock, timed = self, {}

        class Timed(getattr(modes, "Mode", object)):
            def __init__(self, inner):
                self.inner = inner

            def step(self, a_prev):
                t0 = time.perf_counter()
                out = self.inner.step(a_prev)
                clock.total += time.perf_counter() - t0
                return out

        def get(owner):
            inner = owner.__dict__["mode"]
            if id(inner) not in timed:
                timed[id(inner)] = Timed(inner)
            return timed[id(inner)]

        modes.Modes.mode = property(get, lambda owner, mode: owner.__dict__.__setitem__("mode", mode))

    def remove(self) -> None:
        from maneuver.scheduler import modes

        del modes.Modes.mode


def _run(seq: Path, dt: float, h: float, rows: dict | None = None) -> tuple:
    """One run of the sequence, the recording and event log to a temporary folder: (result, steps,
    wall s, CPU s of Runner.run()). `rows`: the recording's rows are timed into it (n, s)."""
    from maneuver.plan import check_sequence
    from maneuver.report.sinks import close_sinks, open_sinks
    from maneuver.scheduler.runner import RunOptions, Runner

    plan = check_sequence(seq, timestep_s=dt, physics_step_s=h)
    with tempfile.TemporaryDirectory() as out:
        runner = Runner(plan, RunOptions(noise=True))
        sinks = open_sinks(plan, Path(out))
        if rows is not None:
            sinks.recorder.write = _timed_rows(sinks.recorder.write, rows)
        w0, c0 = time.perf_counter(), time.process_time()
        res = runner.run(sinks)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        close_sinks(sinks)
    return res, runner.k, wall, cpu


def _timed_rows(write, rows: dict):
    def timed(sig):
        t0 = time.perf_counter()
        write(sig)
        rows["s"] += time.perf_counter() - t0
        rows["n"] += 1
    return timed


def run_case(seq: Path, dt: float, h: float, repeat: int, clock: ModeClock) -> dict:
    """The best of `repeat` plain runs (after one that imports what a run needs), then one run with
    the mode's steps timed for the split."""
    best = None
    for i in range(repeat + 1):
        res, steps, wall, cpu = _run(seq, dt, h)
        if i and (best is None or cpu < best["cpu"]):
            best = {"sim_s": res.duration_s, "steps": steps, "wall": wall, "cpu": cpu, "verdict": res.verdict}
    clock.install()
    rows = {"n": 0, "s": 0.0}
    try:
        _, steps, _, _ = _run(seq, dt, h, rows)
    finally:
        clock.remove()
    best["mode"] = (clock.total - steps * clock.overhead) / steps * best["steps"]
    best["row_us"] = (rows["s"] / rows["n"] - clock.overhead) * 1e6 if rows["n"] else 0.0
    best["steps_a_row"] = steps / rows["n"] if rows["n"] else 0.0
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
    rows = []
    for case in a.cases:
        name, dt_ms, h_ms = case.split(":")
        r = run_case(ROOT / "sequences" / f"{name}.mnv", float(dt_ms) / 1000, float(h_ms) / 1000, a.repeat, clock)
        us, us_mode = 1e6 * r["cpu"] / r["steps"], 1e6 * r["mode"] / r["steps"]
        print(f"| {name} | {dt_ms} ms / {h_ms} ms | {r['sim_s'] / r['wall']:.0f} | {r['sim_s'] / r['cpu']:.0f} | "
              f"{us:.1f} | {us_mode:.1f} | {us - us_mode:.1f} | {r['verdict']} |", flush=True)
        rows.append(f"{name}: a row of recording.csv {r['row_us']:.1f} us, one every {r['steps_a_row']:.0f} control "
                    f"steps ({r['row_us'] / max(r['steps_a_row'], 1.0):.2f} us a step; in the runner's own)")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
