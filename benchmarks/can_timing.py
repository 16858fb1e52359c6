"""The CAN adapter's cost and the real-time pacer's timing on this machine (docs/can.md, performance.md).

    python benchmarks/can_timing.py [host] [can] [process] [codec] [transport] [paced]   # default: all six

0. `host`: the host's own work per control step over CAN (runner, adapter, encoding, decoding), the
   dyno answering at once in the same thread: no transport, no peer.
1. `can`: the shipped coastdown through the CAN adapter and the dyno peer on python-can's virtual
   bus, both in this process (the peer in a thread), unpaced: the host's work per control step (the
   CPU time of the runner's thread: runner, adapter, encoding, decoding, the bus) apart from the
   peer's (the CPU time of its thread), and the wall time per step. The car stands on the rollers as
   `maneuver run` puts it there, so the driver robot's frames go over the bus too.
2. `process`: the same coastdown with the peer in another process (`maneuver dyno-sim`), unpaced, as
   `maneuver run --no-realtime` drives a bench, once on python-can's udp_multicast and once on
   maneuver's unix_dgram (bench/unix_bus.py): real-time factor, the host process's CPU per step, the
   peer process's, and the wall per step.
3. `codec`: encoding and decoding one of each fixed frame of a step, and the codec's general path of
   Python numbers where it has one (`PYTHONPATH=OLD/src` times an older tree's codec).
4. `transport`: the bus alone, between two processes: one frame out and two back (a control step's
   frames of the coastdown), no work on either side, through python-can on unix_dgram and over the
   bare sockets: the floor under `process`.
5. `paced`: the real-time pacer at 100 Hz and 1 kHz: a bare loop paced for 10 s each, and the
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
from maneuver.bench.can_protocol import open_bus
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


class _Metered:
    """A python-can bus that counts the CPU time the calling thread spends in its send and recv: the
    bus's transport (python-can, the interface, the kernel), apart from the host's own work."""

    def __init__(self, bus: can.BusABC):
        self.bus, self.cpu_s = bus, 0.0

    def send(self, msg, timeout=None):
        c = time.thread_time()
        try:
            return self.bus.send(msg, timeout)
        finally:
            self.cpu_s += time.thread_time() - c

    def recv(self, timeout=None):
        c = time.thread_time()
        try:
            return self.bus.recv(timeout)
        finally:
            self.cpu_s += time.thread_time() - c

    def shutdown(self):
        self.bus.shutdown()


def _per_step(host_s: float, bus: _Metered, steps: int) -> str:
    return (f"host {host_s / steps * 1e6:.1f} us CPU (of which the bus's send/recv {bus.cpu_s / steps * 1e6:.1f} us, "
            f"runner and adapter {(host_s - bus.cpu_s) / steps * 1e6:.1f} us)")


def _why(res) -> str:
    return f" ({res.reason})" if res.reason else ""


def _bench_over_can(plan, bus=None) -> CanBench:
    """The CAN bench as the runner builds it: with the car's data sheet (the robot's mirror)."""
    return CanBench(plan.bench, CarOnRollers(plan.vehicle), plan.timestep_s, bus=bus)


class _Answering:
    """A bus whose dyno answers at once, with frames made beforehand by the protocol (alive counters
    moving): what is left of a control step is the host's own work, without a transport or a peer."""

    def __init__(self, proto):
        self.cmd_id, self.queue, self.alive = proto.cmd[0].frame_id, [], 0
        # each measured under the command just sent (CmdCounter: its alive counter, the same as the answer's)
        self.answers = [[proto.measurement(0, 120.0, 20.0, a, False, a), proto.status_frame(True, 0, False, False, 1, a)]
                        for a in range(16)]

    def send(self, msg, timeout=None):
        if msg.arbitration_id == self.cmd_id:
            self.alive = (self.alive + 1) % 16
            self.queue = list(self.answers[self.alive])  # popped from the end: the status first

    def recv(self, timeout=None):
        return self.queue.pop() if self.queue else self.answers[self.alive][1]  # ready, before the first step

    def shutdown(self):
        pass


HOLD = 'vehicle "sedan_1600.toml"\nbench {bench}\nstep s:\n    shift neutral\n    hold 72 km/h for 1000 s\n'


def host_work() -> None:
    """1000 s of road simulation at 72 km/h through the runner and the CAN adapter, the dyno answering
    at once (its rollers at 72 km/h): the runner's step, the command's encoding, the answers' decoding
    and checks; the same hold on the virtual bench for comparison."""
    with tempfile.TemporaryDirectory() as d:  # a project folder of its own: the sequence and its vehicle
        (Path(d) / ".maneuver").write_text("")
        (Path(d) / "sedan_1600.toml").write_text((ROOT / "vehicles" / "sedan_1600.toml").read_text())
        (Path(d) / "hold.mnv").write_text(HOLD.format(bench="single_roller_2wd"))
        # a real bench is named by the operator, on the command line: here the override
        plan, plain = check_sequence(Path(d) / "hold.mnv", bench="can_2wd"), check_sequence(Path(d) / "hold.mnv")
    proto = CanBench(plan.bench, None, plan.timestep_s).proto
    runner = Runner(plan, RunOptions(noise=True), bench=_bench_over_can(plan, _Answering(proto)))
    c0 = time.thread_time()
    res = runner.run()
    host = time.thread_time() - c0
    virtual = Runner(plain, RunOptions(noise=True))
    c1 = time.thread_time()
    virtual.run()
    on_virtual = time.thread_time() - c1
    print(f"host work of a control step over CAN (the dyno answering at once, no transport): "
          f"{host / runner.k * 1e6:.1f} us CPU ({runner.k} steps, {res.verdict}); the same hold on the virtual "
          f"bench {on_virtual / virtual.k * 1e6:.1f} us", flush=True)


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
    metered = _Metered(host_bus)
    bench = _bench_over_can(plan, metered)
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
          f"{_per_step(host, metered, steps)}, peer {peer_cpu[0] / steps * 1e6:.1f} us CPU, "
          f"{wall / steps * 1e6:.0f} us wall; on the virtual bench {on_virtual / virtual.k * 1e6:.1f} us CPU "
          f"(frames {bench.frames})", flush=True)


def _bench_on(folder: Path, interface: str) -> Path:
    """can_2wd on a bus of its own: udp_multicast on a group of its own, or unix_dgram in a folder of
    its own; watchdogs wide enough for a loaded machine (the benchmark measures speed,
    tests/test_can.py the watchdogs)."""
    text = Path(resolve_bench("can_2wd")).read_text()
    if interface == "udp_multicast":
        group = f"239.76.{random.randrange(1, 250)}.{random.randrange(1, 250)}"
        text = text.replace('channel = "239.74.163.2"', f'channel = "{group}"')
    else:
        text = text.replace('interface = "udp_multicast"', f'interface = "{interface}"')
        text = text.replace('channel = "239.74.163.2"', f'channel = "{folder / "bus"}"')
    text = text.replace("watchdog_ms = 50.0", "watchdog_ms = 500.0").replace("host_timeout_ms = 100.0",
                                                                              "host_timeout_ms = 1000.0")
    p = folder / "bench.toml"
    p.write_text(text)
    return p


def between_processes(interface: str = "udp_multicast") -> None:
    """Twice: as `maneuver run --no-realtime` drives it (the real-time factor), then with the bus's
    calls metered (two clock reads a call) for the split of the host's CPU."""
    for metering in (False, True):
        with tempfile.TemporaryDirectory() as d:
            bench_file = _bench_on(Path(d), interface)
            peer = subprocess.Popen([sys.executable, "-m", "maneuver", "dyno-sim", "--bench", str(bench_file),
                                     "--vehicle", str(ROOT / "vehicles" / "sedan_1600.toml"), "--idle-exit", "5"],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            try:
                peer.stdout.readline()  # its bus is open
                plan = check_sequence(COASTDOWN, bench=str(bench_file))
                bus = open_bus(plan.bench.can)
                metered = _Metered(bus) if metering else bus
                runner = Runner(plan, RunOptions(noise=True), bench=_bench_over_can(plan, metered))
                c0, t0 = time.process_time(), time.perf_counter()
                res = runner.run()
                wall, host = time.perf_counter() - t0, time.process_time() - c0
                metered.shutdown()
            finally:
                peer.kill()
                _, peer_cpu = peer.wait(5), _child_cpu_s()
        steps = runner.k
        split = _per_step(host, metered, steps) if metering else f"host {host / steps * 1e6:.1f} us CPU"
        print(f"coastdown over CAN ({interface}, peer in another process, unpaced{', metered' if metering else ''}): "
              f"{res.verdict}{_why(res)}, {res.duration_s:.1f} s simulated in {wall:.1f} s ({res.duration_s / wall:.0f}x "
              f"real time); per step: {split}, peer process {peer_cpu / steps * 1e6:.1f} us CPU (with its start), "
              f"{wall / steps * 1e6:.0f} us wall", flush=True)


def codecs(n: int = 100_000) -> None:
    """Encoding and decoding one of each fixed frame of a step (`encode(*values)`, `decode(data)`), and
    where the codec has one (since its compiled fast path), its general path of Python numbers: run it
    with PYTHONPATH at an older tree for the codec as it was."""
    import timeit

    from maneuver import hot_loop

    proto = CanBench(check_sequence(COASTDOWN, bench="can_2wd").bench).proto
    frames = {"HOST_CMD": (proto.cmd_codec[0], (27.5, -0.35, 0.0, 1, 0, 7, 0)),
              "DYNO_MEAS": (proto.meas_codec[0], (-312.25, 27.4, 7, 0, 6)),
              "DYNO_STATUS": (proto.status_codec, (1, 0, 0, 0, 1, 7, 0))}
    compiled = "compiled" if hot_loop.is_compiled("maneuver.bench.can_codec") else "interpreted"
    for name, (codec, values) in frames.items():
        data = codec.encode(*values)
        t = [timeit.timeit(f, number=n) / n * 1e6 for f in (lambda: codec.encode(*values), lambda: codec.decode(data))]
        line = f"{name} ({compiled}): encode {t[0]:.2f} us, decode {t[1]:.2f} us"
        if hasattr(codec, "_encode_any"):
            g = [timeit.timeit(f, number=n) / n * 1e6 for f in (lambda: codec._encode_any(values),
                                                                lambda: codec._decode_any(data))]
            line += f" (its general path: {g[0]:.2f} us, {g[1]:.2f} us)"
        print(line, flush=True)


def transport(frames_back: int = 2, n: int = 20000) -> None:
    """What the bus alone costs a control step of the coastdown over CAN (one command out, a measurement
    and a status back), between two processes and with no work on either side: over unix_dgram with
    python-can's Message and BusABC (what the adapter and the peer use), and over the same Unix
    datagram sockets with nothing but the system calls. Both ends look for a frame without sleeping."""
    for how in ("bus", "raw"):
        with tempfile.TemporaryDirectory() as d:
            echo = subprocess.Popen([sys.executable, __file__, "_echo", how, d, str(frames_back)],
                                    stdout=subprocess.PIPE, text=True)
            try:
                echo.stdout.readline()  # its end is open
                rt = _round_trips(how, d, frames_back, n)
            finally:
                echo.kill()
                echo.wait(5)
        print(f"transport between two processes ({'unix_dgram through python-can' if how == 'bus' else 'the same sockets, raw'}"
              f", 1 frame out and {frames_back} back, no work): {rt * 1e6:.1f} us a round trip", flush=True)


def _end(how: str, folder: str, name: str):
    """(send(frame), receive(), close()) of one end: a python-can unix_dgram bus, or a bare Unix
    datagram socket."""
    if how == "bus":
        bus = can.Bus(interface="unix_dgram", channel=folder)
        return (lambda frame: bus.send(frame)), (lambda: bus.recv(1.0)), bus.shutdown
    import socket

    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(f"{folder}/{name}")
    other = f"{folder}/{'a' if name == 'b' else 'b'}"

    def receive():
        while True:
            try:
                return sock.recv(64, socket.MSG_DONTWAIT)
            except BlockingIOError:
                pass
    return (lambda frame: sock.sendto(frame, other)), receive, sock.close


def _round_trips(how: str, folder: str, frames_back: int, n: int) -> float:
    send, receive, close = _end(how, folder, "a")
    frame = can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=False) if how == "bus" else bytes(16)
    for i in range(n // 10 + n):  # the first tenth warms up
        if i == n // 10:
            t0 = time.perf_counter()
        send(frame)
        for _ in range(frames_back):
            receive()
    took = (time.perf_counter() - t0) / n
    close()
    return took


def _echo(how: str, folder: str, frames_back: int) -> None:
    send, receive, _close = _end(how, folder, "b")
    print("open", flush=True)
    while True:
        frame = receive()
        for _ in range(frames_back):
            send(frame)


def _child_cpu_s() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)  # the waited-for children of this process so far
    used = r.ru_utime + r.ru_stime
    seen, _CHILD_CPU[0] = _CHILD_CPU[0], used
    return used - seen


_CHILD_CPU = [0.0]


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
    if sys.argv[1:2] == ["_echo"]:  # the other end of `transport`
        _echo(sys.argv[2], sys.argv[3], int(sys.argv[4]))
    # each part's runs, each after the machine reference of its moment
    runs = {"host": [host_work], "can": [over_can],
            "process": [lambda: between_processes("udp_multicast"), lambda: between_processes("unix_dgram")],
            "codec": [codecs], "transport": [transport]}
    parts = set(sys.argv[1:]) or {*runs, "paced"}
    for part, part_runs in runs.items():
        for run in part_runs if part in parts else []:
            print(reference(), flush=True)
            run()
    if "paced" in parts:
        paced_loop(0.01, 10.0)
        paced_loop(0.001, 10.0)
        paced_run()
