"""Issue 6: the CAN bench adapter against the dyno peer over real python-can buses.

In one process both ends share python-can's `virtual` interface (a real bus in memory, not a mock);
between processes they use `udp_multicast`. This machine's kernel has no CAN, so socketcan/vcan
cannot be opened and that test skips with the reason.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import can
import pytest

from maneuver.bench.can_bench import CanBench
from maneuver.bench.dyno_sim import DynoPeer
from maneuver.errors import BenchInitError, RunAborted, SourceErrors
from maneuver.params.lab import Lab
from maneuver.plan import check_sequence
from maneuver.params.bench import load_bench, resolve_bench
from maneuver.report.result import result_dict, write_result
from maneuver.scheduler.clock import RealTimePacer
from maneuver.record.sinks import Sinks
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.session import run_plan
from maneuver.sim.car import CarOnRollers, FourWheelCar

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles"
HOLD = f'vehicle "{VEH / "sedan_1600.toml"}"\nbench can_2wd\nstep s:\n    shift neutral\n' \
       "    accelerate to 50 km/h\n    hold 50 km/h for 60 s\n"


#: the watchdogs of tests that do not test them: longer than any stall of a loaded machine, so a run
#: faults only when the dyno really falls silent (the shipped 50 ms is what a real bench wants)
PATIENT_MS = 10000.0
#: the receive watchdog of the tests that wait for it to fire
WATCHDOG_MS = 2000.0


def patient(plan, watchdog_ms: float = PATIENT_MS):
    """The plan on its CAN bench with both watchdogs (host and dyno) at `watchdog_ms`, after the check
    (which refuses a timestep beyond them, not long ones)."""
    link = plan.bench.can.model_copy(update={"watchdog_ms": watchdog_ms, "host_timeout_ms": PATIENT_MS,
                                             "startup_timeout_s": 60.0})
    return plan.__class__(**{**plan.__dict__, "bench": plan.bench.model_copy(update={"can": link})})


def wait_for(predicate, timeout_s: float = 60.0) -> bool:
    """Poll until `predicate()` holds; the timeout only keeps a broken test from hanging."""
    deadline = time.perf_counter() + timeout_s
    while not predicate() and time.perf_counter() < deadline:
        time.sleep(0.01)
    return predicate()


@contextlib.contextmanager
def peer_on_virtual_bus(plan, faults=None, make=None):
    """A dyno peer serving in a thread on a fresh virtual bus; yields (the host's bus, the peer).
    `make(plan, bus)`: another peer than the lockstep one."""
    channel = f"maneuver-test-{uuid.uuid4().hex}"
    peer_bus = can.Bus(interface="virtual", channel=channel)
    host_bus = can.Bus(interface="virtual", channel=channel)
    peer = make(plan, peer_bus) if make is not None else \
        DynoPeer(plan.bench, plan.vehicle, peer_bus, plan.timestep_s, seed=plan.seed, faults=faults)
    stop = threading.Event()
    th = threading.Thread(target=peer.serve, args=(stop,), daemon=True)
    th.start()
    try:
        yield host_bus, peer
    finally:
        stop.set()
        th.join(5.0)
        host_bus.shutdown()
        peer_bus.shutdown()


def run_over_can(plan, bus, out=None, pacer=None):
    # the runner hands a bench the car it would simulate; a CAN bench keeps only its data sheet
    car = (CarOnRollers if plan.bench.layout == "2wd_single_axle" else FourWheelCar)(plan.vehicle) \
        if plan.vehicle else None
    bench = CanBench(plan.bench, car, plan.timestep_s, bus=bus)
    res = run_plan(plan, out, RunOptions(noise=True, pacer=pacer), bench=bench)
    if out is not None:
        write_result(res, out)
    return res, bench


def lab_for(tmp_path: Path) -> Lab:
    """The lab of these tests: its bench files in tmp_path, and the shipped CAN benches listed (a
    sequence may name a real bench only so: docs/security.md)."""
    return Lab(benches=(str(tmp_path),), real_benches=("can_2wd", "can_4x4"))


def plan_of(tmp_path: Path, text: str = HOLD, watchdog_ms: float = PATIENT_MS):
    p = tmp_path / "s.mnv"
    p.write_text(text)
    plan = check_sequence(p, lab=lab_for(tmp_path))
    return patient(plan, watchdog_ms) if plan.bench.can is not None else plan


def test_the_shipped_coastdown_over_can_matches_the_virtual_bench(tmp_path):
    seq = ROOT / "sequences" / "coastdown.mnv"
    plan = patient(check_sequence(seq, bench="can_2wd"))
    with peer_on_virtual_bus(plan) as (bus, _):
        res, bench = run_over_can(plan, bus, tmp_path / "can")
    ref = Runner(check_sequence(seq), RunOptions(noise=True)).run()
    assert [s.verdict for s in res.steps] == [s.verdict for s in ref.steps] == ["passed", "passed"]
    assert [c.verdict for s in res.steps for c in s.criteria] == [c.verdict for s in ref.steps for c in s.criteria]
    for a, b in zip(res.steps[1].coastdowns, ref.steps[1].coastdowns):
        for x, y in zip(a["bands"], b["bands"]):
            assert x["t_measured_s"] == pytest.approx(y["t_measured_s"], rel=0.01)
    steps = round(res.duration_s / plan.timestep_s)  # the run's clock is k dt
    # the protocol's invariant, whatever the machine's load: one command a control step, and the idle
    # one at the end; each step waited for its measurement, and a status came every 100 ms (its DBC
    # cycle: every 10 commands of 10 ms) and when it changed (a few times: ready, mode, standstill)
    assert bench.frames["sent"] == steps + 1
    assert steps + steps // 10 <= bench.frames["received"] <= steps + steps // 10 + 20
    out = json.loads((tmp_path / "can" / "result.json").read_text())
    assert out["bench"]["kind"] == "can" and out["bus"]["unknown"] == 0


FAULTS = [
    ("silence", f"no valid DYNO_MEAS_0 for {WATCHDOG_MS:g} ms (receive watchdog)"),
    ("stall_alive", "the alive counter of DYNO_MEAS_0 stalled at"),
    ("fault_bit", "the dyno reports a fault: drive fault"),
    ("nan_force", "implausible load-cell force nan N"),
    ("range_force", "implausible load-cell force 40000.0 N"),
    ("garbage", "malformed frame: DYNO_MEAS_0 with"),
]


@pytest.mark.parametrize("fault, cause", FAULTS, ids=[f for f, _ in FAULTS])
def test_a_fault_on_the_bus_ends_in_the_safe_state_with_its_cause(tmp_path, fault, cause):
    # the watchdog that detects silence and a stalled counter is short enough to wait for; the faults
    # the frames themselves show do not need one, and a loaded machine must not trip it before 5 s
    plan = plan_of(tmp_path, watchdog_ms=WATCHDOG_MS if fault in ("silence", "stall_alive") else PATIENT_MS)
    out = tmp_path / "out"
    with peer_on_virtual_bus(plan, {fault: 5.0}) as (bus, peer):
        res, bench = run_over_can(plan, bus, out)
        # the dyno, left alone or asked for an emergency stop, brings its rollers to rest by itself
        assert wait_for(lambda: peer.vb.true_speed_mps <= 1e-3)
    assert res.verdict == "aborted"
    assert cause in res.reason and res.reason.startswith("bench fault: ")
    # faulted at the first step the fault could show in (the run's clock waits for the answers)
    assert 5.0 <= res.duration_s <= 5.0 + 2 * plan.timestep_s
    data = json.loads((out / "result.json").read_text())
    assert data["verdict"] == "aborted" and cause in data["reason"]
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert events[-1]["event"] == "run_end"
    assert any(e["event"] == "abort" and cause in e["reason"] for e in events)
    assert any(e["event"] == "safe_state" for e in events)
    rows = list(csv.reader((out / "recording.csv").open()))
    assert len(rows) - 1 == data["files"]["recording_rows"] and float(rows[-1][0]) == pytest.approx(5.0, abs=0.15)


def test_a_dyno_that_stops_sending_its_status_faults_the_bench(tmp_path):
    """The status watchdog: measurements go on, DYNO_STATUS stops at 5.0 s; three of its 100 ms cycles of
    the run's time later (30 commands) the run ends in the safe state with the cause, unpaced as paced."""
    plan = plan_of(tmp_path)
    out = tmp_path / "out"
    with peer_on_virtual_bus(plan, {"no_status": 5.0}) as (bus, peer):
        res, _ = run_over_can(plan, bus, out)
        assert wait_for(lambda: peer.vb.true_speed_mps <= 1e-3)
    cause = "no DYNO_STATUS for 30 commands, 300 ms of the run (status watchdog)"
    assert res.verdict == "aborted" and res.reason == f"bench fault: {cause}"
    assert 5.3 - 0.1 < res.duration_s <= 5.3 + 2 * plan.timestep_s  # the last status came 0-100 ms before 5.0 s
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert any(e["event"] == "abort" and cause in e["reason"] for e in events)
    assert any(e["event"] == "safe_state" for e in events)


def test_a_dbc_without_a_status_cycle_has_a_status_with_every_answer(tmp_path):
    """The protocol before: a DBC whose DYNO_STATUS has no GenMsgCycleTime; the dyno answers every
    command with a measurement and a status, and the host's status watchdog waits three commands."""
    from maneuver.bench import can_protocol as cp

    dbc = tmp_path / "old.dbc"
    dbc.write_text("\n".join(line for line in cp.dbc_path("dyno.dbc").read_text().splitlines()
                              if "GenMsgCycleTime" not in line) + "\n")
    plan = plan_of(tmp_path, HOLD.replace("60 s", "5 s"))
    link = plan.bench.can.model_copy(update={"dbc": str(dbc)})
    plan = plan.__class__(**{**plan.__dict__, "bench": plan.bench.model_copy(update={"can": link})})
    with peer_on_virtual_bus(plan) as (bus, peer):
        assert peer.proto.status_cycle_s == 0.0
        res, bench = run_over_can(plan, bus)
    steps = round(res.duration_s / plan.timestep_s)
    assert res.verdict == "passed" and bench._status_cmds == 3
    assert bench.frames["received"] >= 2 * steps


def test_without_a_ready_dyno_the_bench_does_not_start(tmp_path):
    plan = plan_of(tmp_path)
    bus = can.Bus(interface="virtual", channel=f"nobody-{uuid.uuid4().hex}")
    params = plan.bench.model_copy(update={"can": plan.bench.can.model_copy(update={"startup_timeout_s": 0.3})})
    plan = plan.__class__(**{**plan.__dict__, "bench": params})
    res, _ = run_over_can(plan, bus)
    bus.shutdown()
    assert res.verdict == "aborted" and "no ready DYNO_STATUS within 0.3 s" in res.reason


def test_a_real_bench_refuses_an_unchecked_plan(tmp_path):
    import dataclasses

    plan = dataclasses.replace(plan_of(tmp_path), checked=False)
    with pytest.raises(BenchInitError, match="has passed 'maneuver check'"):
        Runner(plan, RunOptions())


AT_CAMPAIGN = f'vehicle "{VEH / "compact_1l0_at.toml"}"\nbench can_2wd\n' + """
step drive:
    shift auto
    accelerate to 40 km/h
    repeat 5:
        shift from 2 to 3 at 40 km/h pedal 60 %
    check max shift_time < 2 s
    check max peak_jerk < 30 m/s^3
step coast:
    shift neutral
    accelerate to 100 km/h
    coastdown from 90 km/h to 30 km/h
"""


def test_the_driver_robot_drives_the_car_over_can(tmp_path):
    # the robot's actuators go out in ROBOT_CMD, the car's state comes back in VEHICLE_MEAS: an
    # automatic's tip shifts and a coastdown give what the virtual bench gives
    plan = plan_of(tmp_path, AT_CAMPAIGN)
    with peer_on_virtual_bus(plan) as (bus, _):
        res, bench = run_over_can(plan, bus)
    ref = Runner(plan_of(tmp_path, AT_CAMPAIGN.replace("bench can_2wd\n", "")), RunOptions(noise=True)).run()
    assert res.verdict == ref.verdict == "passed", res.reason
    a, b = res.steps[0].shifts, ref.steps[0].shifts
    assert a["complete"] == b["complete"] == 5
    for x, y in zip(a["list"], b["list"]):
        assert x["shift_time_s"] == pytest.approx(y["shift_time_s"], abs=0.02)
        assert x["engine_rpm_after"] == pytest.approx(y["engine_rpm_after"], rel=0.01)
    for x, y in zip(res.steps[1].coastdowns[0]["bands"], ref.steps[1].coastdowns[0]["bands"]):
        assert x["t_measured_s"] == pytest.approx(y["t_measured_s"], rel=0.01)
    assert bench.frames["unknown"] == 0


@pytest.mark.parametrize("name", ["mu_split", "cornering"])
def test_four_rollers_over_can_give_the_virtual_4x4_results(name):
    # the per-wheel road model on the host, four rollers' frames on the bus, the AWD SUV driven by
    # the robot through ROBOT_CMD
    seq = ROOT / "sequences" / f"{name}.mnv"
    plan = patient(check_sequence(seq, bench="can_4x4"))
    with peer_on_virtual_bus(plan) as (bus, _):
        res, bench = run_over_can(plan, bus)
    ref = Runner(check_sequence(seq), RunOptions(noise=True)).run()
    assert res.verdict == ref.verdict == "passed", res.reason
    for a, b in zip([c for s in res.steps for c in s.criteria], [c for s in ref.steps for c in s.criteria]):
        assert a.name == b.name and a.verdict == b.verdict
        if a.actual is not None and abs(b.actual) > 1e-3:
            # a force difference near zero (two tyres in a bend, a check of +-20 N) is noise: the set
            # speeds' 0.1 mm/s resolution alone moves each tyre's force by about 1.5 N there, and the
            # window's worst value can be either of two extremes of opposite sign (-3.9 N over CAN,
            # +2.4 N on the virtual bench at the 1 ms physics step); a broken path is hundreds of N off
            assert a.actual == pytest.approx(b.actual, rel=0.02, abs=8.0 if a.unit == "N" else 0.01), a.name
    assert bench.info.rollers == 4


def test_change_car_is_refused_on_the_can_bench(tmp_path):
    with pytest.raises(SourceErrors) as e:
        plan_of(tmp_path, HOLD + '    change car "../vehicles/compact_1l0_at.toml"\n'.replace("..", str(ROOT)))
    assert "'change car' is built for the virtual single-axle bench" in str(e.value)


# ---- between processes: the dyno peer as `maneuver dyno-sim`, on udp_multicast ----------------
def udp_bench(tmp_path: Path, group: str) -> Path:
    text = Path(resolve_bench("can_2wd")).read_text().replace('channel = "239.74.163.2"', f'channel = "{group}"')
    text = text.replace("watchdog_ms = 50.0", f"watchdog_ms = {WATCHDOG_MS}")
    text = text.replace("host_timeout_ms = 100.0", f"host_timeout_ms = {PATIENT_MS}")
    assert f"watchdog_ms = {WATCHDOG_MS}" in text and f"host_timeout_ms = {PATIENT_MS}" in text
    p = tmp_path / "bench.toml"
    p.write_text(text)
    return p


def test_two_benches_on_two_groups_do_not_hear_each_other():
    # python-can binds udp_multicast's port on every address; without open_bus's fix Linux hands each
    # socket every group's datagrams, and a test's host heard another test's (or engineer's) dyno
    from types import SimpleNamespace

    from maneuver.bench.can_protocol import open_bus

    group = f"239.76.{random.randrange(1, 250)}.{random.randrange(1, 250)}"
    other = group.rsplit(".", 1)[0] + f".{int(group.rsplit('.', 1)[1]) % 249 + 1}"
    buses = [open_bus(SimpleNamespace(interface="udp_multicast", channel=g, bitrate=None, port=None))
             for g in (group, other, group)]
    try:
        buses[0].send(can.Message(arbitration_id=0x123, data=b"dyno", is_extended_id=False))
        heard = buses[2].recv(5.0)
        assert heard is not None and bytes(heard.data) == b"dyno"  # the own group hears it
        assert buses[1].recv(0.2) is None  # the other group does not (it was sent before the wait)
    finally:
        for b in buses:
            b.shutdown()


def start_peer(bench: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "maneuver", "dyno-sim", "--bench", str(bench), "--vehicle",
                             str(VEH / "sedan_1600.toml"), "--idle-exit", "20", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_the_peer_process_killed_ends_in_the_safe_state(tmp_path):
    group = f"239.74.{random.randrange(1, 250)}.{random.randrange(1, 250)}"
    bench = udp_bench(tmp_path, group)
    peer = start_peer(bench)
    try:
        assert peer.stdout.readline().startswith("dyno peer")  # its bus is open: it answers from now on
        seq = tmp_path / "s.mnv"
        seq.write_text(HOLD.replace("bench can_2wd", 'bench "bench.toml"'))
        plan = check_sequence(seq, lab=lab_for(tmp_path))
        bench_obj = CanBench(plan.bench, CarOnRollers(plan.vehicle), plan.timestep_s)
        # killed once the run is under way: a command is sent each control step
        killer = threading.Thread(target=lambda: wait_for(lambda: bench_obj.frames["sent"] >= 100, 120.0)
                                  and os.kill(peer.pid, signal.SIGKILL))
        killer.start()
        res = run_plan(plan, tmp_path / "out", RunOptions(pacer=RealTimePacer(plan.timestep_s)),
                     bench=bench_obj)
        write_result(res, tmp_path / "out")
        killer.join()
    finally:
        peer.kill()
        peer.wait(5)
    assert res.verdict == "aborted"
    assert f"no valid DYNO_MEAS_0 for {WATCHDOG_MS:g} ms" in res.reason
    assert res.timing["paced"] and res.timing["steps"] >= 99  # the run was going when the dyno died
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert data["reason"] == res.reason


def test_dyno_sim_injects_a_fault_from_the_command_line(tmp_path):
    group = f"239.75.{random.randrange(1, 250)}.{random.randrange(1, 250)}"
    bench = udp_bench(tmp_path, group)
    peer = start_peer(bench, "--fault", "nan_force@2")
    try:
        assert peer.stdout.readline().startswith("dyno peer")
        seq = tmp_path / "s.mnv"
        seq.write_text(HOLD.replace("bench can_2wd", 'bench "bench.toml"'))
        proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(seq), "--out", str(tmp_path / "o"),
                               "--benches", str(tmp_path), "--no-realtime", "--quiet"], capture_output=True, text=True, timeout=120)
    finally:
        peer.kill()
        peer.wait(5)
    assert proc.returncode == 2, proc.stderr
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert "implausible load-cell force nan N" in data["reason"]


def test_socketcan_needs_a_kernel_with_can():
    try:
        bus = can.Bus(interface="socketcan", channel="vcan0")
    except (OSError, can.CanError, ImportError, ValueError) as e:
        pytest.skip(f"socketcan/vcan cannot be opened here (this kernel has no CAN support): {e}")
    bus.shutdown()


# ---- Ctrl-C, SIGTERM, SIGKILL ------------------------------------------------------------------------
def run_cli(tmp_path: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "maneuver", "run", str(ROOT / "sequences" / "coastdown.mnv"),
                             "--out", str(tmp_path / "o"), "--realtime", "--quiet",
                             "--overrun", "warn", *extra],  # a loaded machine's late steps are not what these test
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_rows(path: Path, t_min: float, timeout: float = 30.0) -> float:
    """Poll the recording until a row at or after t_min is on disk; -> that row's time."""
    deadline = time.perf_counter() + timeout
    while time.perf_counter() < deadline:
        if path.exists():
            lines = [x for x in path.read_text().splitlines()[1:] if x.count(",") >= 11]
            if lines and float(lines[-1].split(",")[0]) >= t_min:
                return float(lines[-1].split(",")[0])
        time.sleep(0.05)
    raise AssertionError("the recording did not grow")


@pytest.mark.parametrize("sig, name", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_a_signal_takes_the_controlled_stop_and_leaves_complete_outputs(tmp_path, sig, name):
    proc = run_cli(tmp_path)
    wait_for_rows(tmp_path / "o" / "recording.csv", 2.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2, err
    assert "Traceback" not in err
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["verdict"] == "aborted" and data["reason"].startswith(f"interrupted by {name}")
    assert data["timing"]["paced"] is True
    events = [json.loads(x) for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    assert events[-1]["event"] == "run_end" and any(e["event"] == "safe_state" for e in events)
    rows = list(csv.reader((tmp_path / "o" / "recording.csv").open()))
    assert len(rows) - 1 == data["files"]["recording_rows"]
    # the controlled stop brought the rollers to rest; the recording's rows are 0.1 s apart (10 Hz), so
    # the last one is at most a row before rest, on the bench's 2 m/s^2 ramp (where the rest falls
    # between two rows depends on when the signal came, which is the machine's load)
    rest = next(e for e in events if e["event"] == "safe_state")
    assert rest["how"] == "rollers at rest (stop)"
    assert rest["t_s"] - 0.1 - 1e-6 <= float(rows[-1][0]) <= rest["t_s"]
    assert float(rows[-1][1]) <= 2.0 * 3.6 * 0.1 + 0.1


def test_sigkill_leaves_a_recording_readable_up_to_the_last_second(tmp_path):
    proc = run_cli(tmp_path)
    path = tmp_path / "o" / "recording.csv"
    first = wait_for_rows(path, 2.0)
    seen = wait_for_rows(path, first + 1.0)  # a later flush (every second of run time) on disk
    proc.kill()
    proc.wait(10)
    lines = path.read_text().splitlines()
    header, rows = lines[0].split(","), [x.split(",") for x in lines[1:]]
    complete = [r for r in rows if len(r) == len(header)]
    assert len(complete) >= len(rows) - 1  # at most the last line is cut
    assert all(float(r[0]) >= 0.0 for r in complete)  # every whole row reads
    assert float(complete[-1][0]) >= seen  # what was flushed before the kill survives it


# ---- pacing -----------------------------------------------------------------------------------------------
def test_a_1_kHz_paced_run_reports_its_lateness(tmp_path):
    text = f'vehicle "{VEH / "sedan_1600.toml"}"\ntimestep 1 ms\nstep s:\n    shift neutral\n' \
           "    accelerate to 20 km/h at 2 m/s^2\n    hold 20 km/h for 1 s\n"
    plan = plan_of(tmp_path, text)
    pacer = RealTimePacer(0.001, "warn")
    t0 = time.perf_counter()
    res = Runner(plan, RunOptions(pacer=pacer)).run()
    wall = time.perf_counter() - t0
    assert res.verdict == "passed"
    tm = result_dict(res)["timing"]
    assert tm["paced"] and tm["period_s"] == 0.001 and tm["steps"] == round(res.duration_s / 0.001)
    assert wall >= res.duration_s * 0.98  # really paced to the wall clock
    # how late is the machine's load; that it is measured and ordered is the pacer's
    assert 0.0 <= tm["lateness_us"]["p50"] <= tm["lateness_us"]["p99"] <= tm["lateness_us"]["max"]


def test_steps_longer_than_the_period_trigger_the_overrun_policy(tmp_path):
    # a body that takes longer than the period: an observer of every step that needs 2 ms, at 1 kHz
    text = f'vehicle "{VEH / "sedan_1600.toml"}"\ntimestep 1 ms\nrecord at 1000 Hz\nstep s:\n    shift neutral\n' \
           "    accelerate to 20 km/h\n    hold 20 km/h for 5 s\n"
    plan = plan_of(tmp_path, text)
    pacer = RealTimePacer(plan.timestep_s, "stop", stop_after=20)
    slow = RunOptions(pacer=pacer, publish_every_s=0.001)
    res = Runner(plan, slow).run(Sinks(observer=lambda snap: time.sleep(0.002)))
    assert res.verdict == "aborted"
    assert res.reason.startswith("real time lost: 20 control steps in a row overran their 1 ms period")
    assert res.timing["max_consecutive_overruns"] >= 20 and res.timing["overruns"] >= 20


def test_the_pacer_counts_overruns_and_warns_without_stopping():
    pacer = RealTimePacer(0.001, "warn")
    pacer.start()
    for k in range(1, 21):
        if k % 4 == 0:
            time.sleep(0.003)  # this step's work takes three periods
        pacer.wait_until(k * 0.001)
    st = pacer.statistics()
    assert st["steps"] == 20 and st["overruns"] >= 5 and st["policy"] == "warn"
    stopper = RealTimePacer(0.001, "stop", stop_after=3)
    stopper.start()
    with pytest.raises(RunAborted, match="3 control steps in a row overran"):
        for k in range(1, 10):
            time.sleep(0.002)
            stopper.wait_until(k * 0.001)


# ---- the safety layer --------------------------------------------------------------------------------------
@pytest.mark.parametrize("limits, reaction, text", [
    ("speed_kmh = { stop = 60.0 }", "stop", "safety limit: speed 60.0 km/h above 60 km/h (stop)"),
    ("speed_kmh = { warn = 40.0, hold = 60.0 }", "hold", "(hold)"),
    ("accel_mps2 = { emergency = 0.5 }", "emergency", "safety limit: acceleration 1.0 m/s^2 above 0.5 m/s^2 (emergency)"),
])
def test_safety_limits_react_in_grades(tmp_path, limits, reaction, text):
    bench = (ROOT / "src" / "maneuver" / "benches" / "single_roller_2wd.toml").read_text() + f"\n[safety]\n{limits}\n"
    (tmp_path / "b.toml").write_text(bench)
    plan = plan_of(tmp_path, f'vehicle "{VEH / "sedan_1600.toml"}"\nbench "b.toml"\nstep s:\n    shift neutral\n'
                             "    accelerate to 80 km/h\n    hold 80 km/h for 5 s\n")
    res = run_plan(plan, tmp_path / "o", RunOptions())
    assert res.verdict == "aborted" and text in res.reason
    events = [json.loads(x) for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    abort = next(e for e in events if e["event"] == "abort")
    assert abort["reaction"] == reaction
    if reaction == "hold":
        assert any(e["event"] == "safety" and e["level"] == "warn" for e in events)
        rows = list(csv.reader((tmp_path / "o" / "recording.csv").open()))[1:]
        # the speed was held for hold_s (5 s) before the ramp down
        held = [r for r in rows if float(r[0]) > abort["t_s"] and abs(float(r[1]) - 60.0) < 1.0]
        assert len(held) >= 45
    safe = next(e for e in events if e["event"] == "safe_state")
    assert reaction in safe["how"]


def test_safety_thresholds_must_rise(tmp_path):
    bench = (ROOT / "src" / "maneuver" / "benches" / "single_roller_2wd.toml").read_text() + \
        "\n[safety]\nspeed_kmh = { warn = 150.0, stop = 100.0 }\n"
    (tmp_path / "b.toml").write_text(bench)
    with pytest.raises(Exception, match="the thresholds must rise"):
        load_bench(tmp_path / "b.toml")


def test_an_unknown_interface_is_a_located_error(tmp_path):
    text = Path(resolve_bench("can_2wd")).read_text().replace('interface = "udp_multicast"', 'interface = "udp_multicst"')
    (tmp_path / "b.toml").write_text(text)
    (tmp_path / "s.mnv").write_text(HOLD.replace("bench can_2wd", 'bench "b.toml"'))
    with pytest.raises(SourceErrors) as e:
        check_sequence(tmp_path / "s.mnv", lab=lab_for(tmp_path))
    assert f"{tmp_path / 'b.toml'}:11:13: error: can.interface: unknown python-can interface 'udp_multicst'; " \
           "did you mean 'udp_multicast'?" in str(e.value)


def test_a_bus_that_cannot_be_opened_aborts_with_complete_outputs(tmp_path, monkeypatch):
    import maneuver.bench.can_protocol as cp

    def refuse(link, **kw):
        raise OSError("no such device")

    monkeypatch.setattr(cp, "open_bus", refuse)  # stands in for a missing adapter: no device here
    plan = plan_of(tmp_path)
    res = run_plan(plan, tmp_path / "o", RunOptions())
    write_result(res, tmp_path / "o")
    assert res.verdict == "aborted"
    assert res.reason == "bench fault: cannot open the CAN bus (udp_multicast, 239.74.163.2): no such device"
    assert json.loads((tmp_path / "o" / "result.json").read_text())["verdict"] == "aborted"


def test_a_warning_is_logged_again_on_the_next_excursion(tmp_path):
    bench = (ROOT / "src" / "maneuver" / "benches" / "single_roller_2wd.toml").read_text() + \
        "\n[safety]\nspeed_kmh = { warn = 50.0 }\n"
    (tmp_path / "b.toml").write_text(bench)
    plan = plan_of(tmp_path, f'vehicle "{VEH / "sedan_1600.toml"}"\nbench "b.toml"\nstep s:\n    shift neutral\n'
                             "    accelerate to 60 km/h\n    accelerate to 30 km/h\n    accelerate to 60 km/h\n")
    res = run_plan(plan, tmp_path / "o", RunOptions())
    assert res.verdict == "passed"
    events = [json.loads(x) for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    assert sum(e["event"] == "safety" for e in events) == 2


def test_an_emergency_on_a_can_bench_sends_the_dyno_its_emergency_stop(tmp_path):
    text = Path(resolve_bench("can_2wd")).read_text().replace("accel_mps2 = { stop = 5.0, emergency = 8.0 }",
                                                              "accel_mps2 = { emergency = 0.5 }")
    (tmp_path / "b.toml").write_text(text)
    plan = plan_of(tmp_path, HOLD.replace("bench can_2wd", 'bench "b.toml"'))
    with peer_on_virtual_bus(plan) as (bus, peer):
        res, _ = run_over_can(plan, bus, tmp_path / "o")
        assert wait_for(lambda: peer.estop)
    assert res.verdict == "aborted" and "(emergency)" in res.reason
    events = [json.loads(x) for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    assert any(e["event"] == "safe_state" and e["how"] == "emergency stop sent to the bench" for e in events)


def test_a_bus_error_while_receiving_faults_the_bench(tmp_path):
    plan = plan_of(tmp_path)

    class Failing(can.BusABC):  # a real python-can bus whose driver reports an error on receive
        def __init__(self):
            super().__init__(channel="failing")

        def send(self, msg, timeout=None):
            pass

        def _recv_internal(self, timeout):
            raise can.CanOperationError("controller in bus-off")

    bus = Failing()
    res, _ = run_over_can(plan, bus)
    bus.shutdown()
    assert res.verdict == "aborted"
    assert res.reason == "bench fault: the CAN bus failed while receiving: controller in bus-off"


def test_a_timestep_beyond_the_dynos_watchdog_is_refused(tmp_path):
    with pytest.raises(SourceErrors) as e:
        plan_of(tmp_path, HOLD.replace("bench can_2wd", "bench can_2wd\ntimestep 100 ms"))
    assert "leaves the dyno without a command for longer than its watchdog (100 ms" in str(e.value)


@pytest.mark.parametrize("args, message", [
    (["--bench", "can_4x4"], "a 4x4 bench carries a car with a [physical] table: give --vehicle FILE"),
    (["--step", "0ms"], "--step must lie between 0.1 ms and 100 ms"),
    (["--fault", "nonsense@1"], "unknown fault 'nonsense'"),
    (["--bench", "single_roller_2wd"], "has no [can] table"),
])
def test_dyno_sim_refuses_bad_options_clearly(args, message):
    proc = subprocess.run([sys.executable, "-m", "maneuver", "dyno-sim", *args], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_the_dyno_sim_help_names_every_fault_it_can_inject():
    """The parser keeps its list by hand (it must not import the peer, for start-up): it names them all."""
    from maneuver.bench.dyno_sim import FAULTS

    done = subprocess.run([sys.executable, "-m", "maneuver", "dyno-sim", "--help"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    help_text = " ".join(done.stdout.split())
    assert all(name in help_text for name in FAULTS), [n for n in FAULTS if n not in help_text]
