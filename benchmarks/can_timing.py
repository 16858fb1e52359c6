"""The CAN adapter's cost and the real-time pacer's timing on this machine (docs/can.md, performance.md).

    python benchmarks/can_timing.py [can] [process] [paced]      # default: all three

1. `can`: the shipped coastdown through the CAN adapter and the dyno peer on python-can's virtual
   bus, both in this process (the peer in a thread), unpaced: the host's work per control step (the
   CPU time of the runner's thread: runner, adapter, encoding, decoding, the bus) apart from the
   peer's (the CPU time of its thread), and the wall time per step. The car stands on the rollers as
   `maneuver run` puts it there, so the driver robot's frames go over the bus too.
2. `process`: the same coastdown with the peer in another process (`maneuver dyno-sim`) on
   udp_multicast, unpaced, as `maneuver run --no-realtime` drives a bench: real-time factor, the
   host process's CPU per step, and the wall per step.
3. `paced`: the real-time pacer at 100 Hz and 1 kHz: a bare loop paced for 10 s each, and the
   sedan's coastdown start paced at 1 kHz through the runner, with their lateness statistics.

Before each part, the machine reference of benchmarks/realtime.py (a bare Python loop) is measured,
since this machine is shared and its speed varies by the minute.
"""

from __future__ import annotations

import random
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path

import can

from maneuver.bench.can_bench import CanBench
from maneuver.bench.dyno_sim import DynoPeer
from maneuver.params.bench import resolve_bench
from maneuver.plan import check_sequence
from maneuver.scheduler.clock import RealTimePacer
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.session import run_plan
from maneuver.sim.car import CarOnRollers

ROOT = Path(__file__).resolve().parent.parent
COASTDOWN = ROOT / "sequences" / "coastdown.mnv"
sys.path.insert(0, str(Path(__file__).resolve().parent))


def reference() -> str:
    from realtime import bare_loop_steps_per_s, hot_loop_state  # benchmarks/realtime.py

    return f"reference: bare Python loop {bare_loop_steps_per_s() / 1e6:.1f} M steps/s; hot loop {hot_loop_state()}"


def _why(res) -> str:
    return f" ({res.reason})" if res.reason else ""


def _bench_over_can(plan, bus=None) -> CanBench:
    """The CAN bench as the runner builds it: with the car's data sheet (the robot's mirror)."""
    return CanBench(plan.bench, CarOnRollers(plan.vehicle), plan.timestep_s, bus=bus)


def over_can() -> None:
    plan = check_sequence(COASTDOWN, bench="can_2wd")
    channel = uuid.uuid4().hex
    peer_bus, host_bus = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    stop = threading.Event()
    peer = DynoPeer(plan.bench, plan.vehicle, peer_bus, plan.timestep_s, seed=plan.seed)
    peer_cpu = []

    def serve():
        c0 = time.thread_time()
        peer.serve(stop)
        peer_cpu.append(time.thread_time() - c0)

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    bench = _bench_over_can(plan, host_bus)
    runner = Runner(plan, RunOptions(noise=True), bench=bench)
    c0, t0 = time.thread_time(), time.perf_counter()
    res = runner.run()
    wall, host = time.perf_counter() - t0, time.thread_time() - c0
    stop.set()
    th.join()
    host_bus.shutdown()
    peer_bus.shutdown()
    steps = runner.k
    virtual = Runner(check_sequence(COASTDOWN), RunOptions(noise=True))
    c1 = time.thread_time()
    virtual.run()
    on_virtual = time.thread_time() - c1
    print(f"coastdown over CAN (virtual bus, peer in a thread, unpaced): {res.verdict}{_why(res)}, {res.duration_s:.1f} s "
          f"simulated in {wall:.1f} s ({res.duration_s / wall:.0f}x real time), {steps} control steps; per step: "
          f"host {host / steps * 1e6:.1f} us CPU, peer {peer_cpu[0] / steps * 1e6:.1f} us CPU, "
          f"{wall / steps * 1e6:.0f} us wall; on the virtual bench {on_virtual / virtual.k * 1e6:.1f} us CPU "
          f"(frames {bench.frames})", flush=True)


def _udp_bench(folder: Path) -> Path:
    """can_2wd on a multicast group of its own; watchdogs wide enough for a loaded machine (the
    benchmark measures speed, tests/test_can.py the watchdogs)."""
    group = f"239.76.{random.randrange(1, 250)}.{random.randrange(1, 250)}"
    text = Path(resolve_bench("can_2wd")).read_text().replace('channel = "239.74.163.2"', f'channel = "{group}"')
    text = text.replace("watchdog_ms = 50.0", "watchdog_ms = 500.0").replace("host_timeout_ms = 100.0",
                                                                              "host_timeout_ms = 1000.0")
    p = folder / "bench.toml"
    p.write_text(text)
    return p


def between_processes() -> None:
    with tempfile.TemporaryDirectory() as d:
        bench_file = _udp_bench(Path(d))
        peer = subprocess.Popen([sys.executable, "-m", "maneuver", "dyno-sim", "--bench", str(bench_file),
                                 "--vehicle", str(ROOT / "vehicles" / "sedan_1600.toml"), "--idle-exit", "5"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            peer.stdout.readline()  # its bus is open
            plan = check_sequence(COASTDOWN, bench=str(bench_file))
            runner = Runner(plan, RunOptions(noise=True), bench=_bench_over_can(plan))
            c0, t0 = time.process_time(), time.perf_counter()
            res = runner.run()
            wall, host = time.perf_counter() - t0, time.process_time() - c0
        finally:
            peer.kill()
            peer.wait(5)
    steps = runner.k
    print(f"coastdown over CAN (udp_multicast, peer in another process, unpaced): {res.verdict}{_why(res)}, "
          f"{res.duration_s:.1f} s simulated in {wall:.1f} s ({res.duration_s / wall:.0f}x real time); per step: "
          f"host {host / steps * 1e6:.1f} us CPU, {wall / steps * 1e6:.0f} us wall", flush=True)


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
    parts = set(sys.argv[1:]) or {"can", "process", "paced"}
    if "can" in parts:
        print(reference(), flush=True)
        over_can()
    if "process" in parts:
        print(reference(), flush=True)
        between_processes()
    if "paced" in parts:
        paced_loop(0.01, 10.0)
        paced_loop(0.001, 10.0)
        paced_run()
