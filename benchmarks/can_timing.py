"""The CAN adapter's cost and the real-time pacer's timing on this machine (docs/can.md, performance.md).

    python benchmarks/can_timing.py

1. One coastdown control step through the CAN adapter and the dyno peer on python-can's virtual bus
   (both in this process, unpaced): what cantools and the bus add to a step.
2. The real-time pacer at 100 Hz and 1 kHz: a bare loop paced for 10 s each, and the sedan's
   coastdown start paced at 1 kHz through the runner, with their lateness statistics.
"""

from __future__ import annotations

import tempfile
import threading
import time
import uuid
from pathlib import Path

import can

from maneuver.bench.can_bench import CanBench
from maneuver.bench.dyno_sim import DynoPeer
from maneuver.plan import check_sequence
from maneuver.scheduler.clock import RealTimePacer
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.session import run_plan

ROOT = Path(__file__).resolve().parent.parent


def over_can() -> None:
    seq = ROOT / "sequences" / "coastdown.mnv"
    plan = check_sequence(seq, bench="can_2wd")
    channel = uuid.uuid4().hex
    peer_bus, host_bus = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    stop = threading.Event()
    peer = DynoPeer(plan.bench, plan.vehicle, peer_bus, plan.timestep_s)
    th = threading.Thread(target=peer.serve, args=(stop,), daemon=True)
    th.start()
    t0 = time.perf_counter()
    res = Runner(plan, RunOptions(), bench=CanBench(plan.bench, None, plan.timestep_s, bus=host_bus)).run()
    wall = time.perf_counter() - t0
    stop.set()
    th.join()
    host_bus.shutdown()
    peer_bus.shutdown()
    steps = round(res.duration_s / plan.timestep_s)
    t1 = time.perf_counter()
    Runner(check_sequence(seq), RunOptions()).run()
    virtual = time.perf_counter() - t1
    print(f"coastdown over CAN (virtual bus, peer in a thread): {res.verdict}, {res.duration_s:.1f} s simulated in "
          f"{wall:.1f} s ({res.duration_s / wall:.0f}x real time), {wall / steps * 1e6:.0f} us a control step; "
          f"on the virtual bench {virtual / steps * 1e6:.1f} us")


def paced_loop(period: float, seconds: float) -> None:
    pacer = RealTimePacer(period, "warn")
    pacer.start()
    for k in range(1, round(seconds / period) + 1):
        pacer.wait_until(k * period)
    st = pacer.statistics()
    lat = st["lateness_us"]
    print(f"bare loop paced at {1 / period:g} Hz for {seconds:g} s: {st['steps']} steps, lateness p50 {lat['p50']} us, "
          f"p99 {lat['p99']} us, max {lat['max']} us, {st['overruns']} overruns ({st['overrun_pct']} %)")


def paced_run() -> None:
    with tempfile.TemporaryDirectory() as d:
        seq = Path(d) / "s.mnv"
        seq.write_text(f'vehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\ntimestep 1 ms\nstep s:\n'
                       "    shift neutral\n    accelerate to 30 km/h\n    hold 30 km/h for 2 s\n")
        plan = check_sequence(seq)
        pacer = RealTimePacer(0.001, "warn")
        res = run_plan(plan, Path(d) / "o", RunOptions(pacer=pacer))
    st = res.timing
    lat = st["lateness_us"]
    print(f"runner paced at 1 kHz (sedan, {res.duration_s:.1f} s): {st['steps']} steps, lateness p50 {lat['p50']} us, "
          f"p99 {lat['p99']} us, max {lat['max']} us, {st['overruns']} overruns ({st['overrun_pct']} %)")


if __name__ == "__main__":
    over_can()
    paced_loop(0.01, 10.0)
    paced_loop(0.001, 10.0)
    paced_run()
