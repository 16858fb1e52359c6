"""Issue 18 item 3: a dyno peer on its own clock (`maneuver dyno-sim --free-running 1000`), in
another process on udp_multicast, against the host paced in real time: a coastdown and a driven
warm-up give the virtual bench's verdicts and band times, and faults still end in the safe state.

Each test's bus has a port of its own: on Linux every socket bound to a UDP port hears every
multicast group joined on that port, so CAN tests running at the same time would hear each other.
A machine too loaded to keep real time (the pacer's overruns) cannot compare two clocks: those
tests then skip, saying so. The faults are taken to the safe state whatever the load.
"""

from __future__ import annotations

import random
import subprocess
import sys
from pathlib import Path

import pytest

from maneuver.bench.can_bench import CanBench
from maneuver.params.bench import resolve_bench
from maneuver.plan import check_sequence
from maneuver.scheduler.clock import RealTimePacer
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.session import run_plan
from maneuver.sim.car import CarOnRollers

from test_can import lab_for

ROOT = Path(__file__).resolve().parent.parent
SEDAN = ROOT / "vehicles" / "sedan_1600.toml"
COMPACT = ROOT / "vehicles" / "compact_1l0_mt.toml"
COASTDOWN = f'''sequence "coastdown against a free-running dyno"
vehicle "{SEDAN}"
bench {{bench}}
step cd:
    shift neutral
    accelerate to 65 km/h at 2 m/s^2
    coastdown from 60 km/h to 30 km/h in bands of 10 km/h
    check band_time within 2 %
monitor:
    speed < 140 km/h else stop
'''
WARMUP = f'''sequence "warm-up against a free-running dyno"
vehicle "{COMPACT}"
bench {{bench}}
step warm_up:
    shift auto
    drive cycle "warmup.csv"
    check trace within epa window
    check rmsse < 0.8 km/h
'''
TRACE = "time_s,speed_kmh\n0,0\n2,0\n12,40\n30,40\n40,60\n52,60\n62,20\n68,0\n72,0\n"
OVERRUNS_PCT = 1.0  # more than this and the host did not keep real time: timings are not comparable
# nor after one stall this many periods long: meanwhile the dyno's clock held the rollers at the last set
# point, and the road model, told nothing of it, reads an inertia force that was not there
STALL_PERIODS = 3


def bench_file(tmp_path: Path) -> Path:
    """can_2wd on a multicast group and a UDP port of this test's own."""
    text = Path(resolve_bench("can_2wd")).read_text().replace(
        'channel = "239.74.163.2"', f'channel = "239.77.{random.randrange(1, 250)}.{random.randrange(1, 250)}"'
    ).replace('interface = "udp_multicast"', f'interface = "udp_multicast"\nport = {random.randrange(20000, 60000)}')
    p = tmp_path / "bench.toml"
    p.write_text(text)
    return p


def free_peer(bench: Path, vehicle: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "maneuver", "dyno-sim", "--bench", str(bench), "--vehicle",
                             str(vehicle), "--idle-exit", "2", "--free-running", "1000", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def against_free_peer(tmp_path: Path, text: str, vehicle: Path, *extra: str):
    """-> (the run against a free-running peer process, the same sequence on the virtual bench, the
    peer's own report of its clock)."""
    bench = bench_file(tmp_path)
    (tmp_path / "s.mnv").write_text(text.format(bench='"bench.toml"'))
    (tmp_path / "v.mnv").write_text(text.format(bench="single_roller_2wd"))
    (tmp_path / "warmup.csv").write_text(TRACE)
    peer = free_peer(bench, vehicle, *extra)
    try:
        assert peer.stdout.readline().startswith("dyno peer")
        plan = check_sequence(tmp_path / "s.mnv", lab=lab_for(tmp_path))  # its bench file is the lab's
        res = run_plan(plan, tmp_path / "out", RunOptions(pacer=RealTimePacer(plan.timestep_s)),
                       bench=CanBench(plan.bench, CarOnRollers(plan.vehicle), plan.timestep_s))
        out, err = peer.communicate(timeout=30)  # it ends by itself once the host has gone (--idle-exit)
    finally:
        peer.kill()
    ref = Runner(check_sequence(tmp_path / "v.mnv"), RunOptions(noise=True)).run()
    clock = [line for line in out.splitlines() if line.startswith("free-running:")]
    assert clock, err[-2000:]
    return res, ref, clock[0]


def kept_real_time(res) -> None:
    """Two clocks agree only if the host kept its pace: on a machine too loaded for that (the pacer's
    overruns; a receive watchdog that fired at a late answer) the comparison is not possible."""
    timing = res.timing
    pct = timing["overrun_pct"] or 0.0
    worst_ms = (timing["lateness_us"]["max"] or 0.0) / 1e3
    # a free-running dyno holds its speed while the host is late: a driven car then pushes against
    # it, and the road model's acceleration after the stall trips the safety layer, as on a real
    # bench; a late step of more than one period ends such a comparison too
    stalled_into_safety = "safety limit" in (res.reason or "") and worst_ms > timing["period_s"] * 1e3
    if pct > OVERRUNS_PCT or worst_ms > STALL_PERIODS * timing["period_s"] * 1e3 \
            or "receive watchdog" in (res.reason or "") or stalled_into_safety:
        pytest.skip(f"the machine is too loaded to keep real time ({pct:.1f} % of the control steps overran, "
                    f"the worst {worst_ms:.0f} ms late): the timings of two clocks are not comparable")


def test_a_coastdown_against_a_dyno_on_its_own_clock(tmp_path):
    res, ref, clock = against_free_peer(tmp_path, COASTDOWN, SEDAN)
    assert "Hz of its clock, asked 1000" in clock
    kept_real_time(res)
    assert [s.verdict for s in res.steps] == [s.verdict for s in ref.steps] == ["passed"], res.reason
    assert [c.verdict for c in res.steps[0].criteria] == [c.verdict for c in ref.steps[0].criteria]
    bands = list(zip(res.steps[0].coastdowns[0]["bands"], ref.steps[0].coastdowns[0]["bands"]))
    assert len(bands) == 3
    for a, b in bands:
        assert a["t_measured_s"] == pytest.approx(b["t_measured_s"], rel=0.005)


def test_a_driven_warm_up_against_a_dyno_on_its_own_clock(tmp_path):
    res, ref, clock = against_free_peer(tmp_path, WARMUP, COMPACT)
    kept_real_time(res)
    assert res.verdict == ref.verdict == "passed", res.reason
    assert [c.verdict for c in res.steps[0].criteria] == [c.verdict for c in ref.steps[0].criteria]


@pytest.mark.parametrize("fault, cause", [
    ("silence", "no valid DYNO_MEAS_0 for 50 ms (receive watchdog)"),
    ("fault_bit", "the dyno reports a fault: drive fault"),
    ("nan_force", "implausible load-cell force nan N"),
])
def test_faults_of_a_free_running_dyno_end_in_the_safe_state(tmp_path, fault, cause):
    res, _, clock = against_free_peer(tmp_path, COASTDOWN, SEDAN, "--fault", f"{fault}@3")
    assert res.verdict == "aborted" and cause in res.reason
    assert res.duration_s < 3.0 + 5.0  # taken at the fault, not at the end of the sequence


@pytest.mark.parametrize("args, message", [
    (["--free-running", "5"], "--free-running takes a rate between 10 and 10000 Hz, got 5"),
    (["--free-running", "1000", "--time-scale", "0"], "--time-scale lies between 0.01 and 100, got 0"),
    (["--free-running", "1000", "--jitter", "0.7"], "--jitter is a fraction in [0, 0.5), got 0.7"),
])
def test_dyno_sim_refuses_bad_free_running_options(args, message):
    proc = subprocess.run([sys.executable, "-m", "maneuver", "dyno-sim", "--bench", "can_2wd", "--vehicle", str(SEDAN),
                           *args], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.strip() == f"error: {message}"


class _SilentCounter:
    """A dyno whose firmware leaves CmdCounter at 0 (a DBC from before the signal, on the peer's side)."""
    measured_under = property(lambda self: 0, lambda self, v: None)


def _exchange(tmp_path, peer_kind, accels, dbc=None, pause_s=0.05, plan=None):
    """Open a CAN bench against an in-process peer on a virtual bus and step it with `accels` (one
    per step; on a bench of several rollers, a list per step); -> the set acceleration each answer
    was paired with (roller 0's, or every roller's: bench.accels_in_force; None: no pairing)."""
    import time

    from maneuver.sim.car import FourWheelCar
    from test_can import peer_on_virtual_bus, plan_of

    plan = plan or plan_of(tmp_path)
    if dbc is not None:
        plan = plan.__class__(**{**plan.__dict__, "bench": plan.bench.model_copy(
            update={"can": plan.bench.can.model_copy(update={"dbc": str(dbc)})})})
    multi = isinstance(accels[0], list)
    named = []
    with peer_on_virtual_bus(plan, make=peer_kind) as (host_bus, _):
        bench = CanBench(plan.bench, (FourWheelCar if multi else CarOnRollers)(plan.vehicle), plan.timestep_s,
                         bus=host_bus)
        try:
            bench.open()
            for k, a in enumerate(accels):
                if multi:
                    bench.step_each([0.1 * (k + 1)] * len(a), a)
                else:
                    bench.step(0.1 * (k + 1), a)
                paired = bench.accels_in_force
                named.append(None if paired is None else list(paired) if multi else paired[0])
                time.sleep(pause_s)  # a free-running peer's clock steps meanwhile
        finally:
            bench.close()
    return named


def _lockstep(plan, bus, dbc=None):
    from maneuver.bench.dyno_sim import DynoPeer

    return DynoPeer(plan.bench, plan.vehicle, bus, plan.timestep_s, dbc=dbc)


def _free_running(plan, bus):
    from maneuver.bench.dyno_sim import FreeRunningPeer

    return FreeRunningPeer(plan.bench, plan.vehicle, bus, 1000.0)


ACCELS = [0.25, 0.5, 0.75, 1.0, 1.25]


@pytest.mark.parametrize("free_running", [False, True], ids=["lockstep", "free-running"])
def test_a_measurement_names_the_command_it_was_taken_under(tmp_path, free_running):
    """A lockstep peer steps under a command, then measures: its answer names that command. A
    free-running one answers at once, with what it measured since the command before: it names
    that one. The host pairs the load cell with the set acceleration of the command named (XIL-1);
    paired with the last one sent, a free-running dyno's launch read a roller inertia force one
    command stale, and the road model's acceleration overshot into the safety limit."""
    named = _exchange(tmp_path, _free_running if free_running else _lockstep, ACCELS)
    assert named == ([0.0] + ACCELS[:-1] if free_running else ACCELS)


@pytest.mark.parametrize("free_running", [False, True], ids=["lockstep", "free-running"])
def test_each_roller_of_a_4x4_names_its_command(tmp_path, free_running):
    """The same per roller: the per-wheel road model pairs each roller's cell with its own."""
    from maneuver.bench.dyno_sim import DynoPeer, FreeRunningPeer
    from test_can import patient

    plan = patient(check_sequence(ROOT / "sequences" / "mu_split.mnv", bench="can_4x4"))
    accels = [[0.1 * k + 0.01 * r for r in range(4)] for k in range(1, 6)]
    peer = (lambda p, bus: FreeRunningPeer(p.bench, p.vehicle, bus, 1000.0)) if free_running else \
        (lambda p, bus: DynoPeer(p.bench, p.vehicle, bus, p.timestep_s))
    named = _exchange(tmp_path, peer, accels, plan=plan)
    assert named == ([[0.0] * 4] + accels[:-1] if free_running else accels)


def test_a_dbc_without_cmd_counter_pairs_with_the_last_command(tmp_path):
    from maneuver.bench import can_protocol as cp

    old = tmp_path / "old.dbc"
    old.write_text("\n".join(line for line in cp.dbc_path("dyno.dbc").read_text().splitlines() if "CmdCounter" not in line))
    named = _exchange(tmp_path, lambda plan, bus: _lockstep(plan, bus, dbc=old), ACCELS, dbc=old, pause_s=0.0)
    assert named == [None] * len(ACCELS)  # no pairing: the road model takes its last set acceleration


def test_a_dyno_that_does_not_fill_cmd_counter_faults_the_bench(tmp_path):
    from maneuver.bench.can_bench import MAX_MEASUREMENT_LAG
    from maneuver.bench.dyno_sim import DynoPeer
    from maneuver.errors import BenchFault

    silent = type("SilentPeer", (_SilentCounter, DynoPeer), {})
    with pytest.raises(BenchFault) as e:
        _exchange(tmp_path, lambda plan, bus: silent(plan.bench, plan.vehicle, bus, plan.timestep_s),
                  [0.5] * (MAX_MEASUREMENT_LAG + 2), pause_s=0.0)
    assert f"DYNO_MEAS_0 names command 0, sent {MAX_MEASUREMENT_LAG} commands ago: the dyno does not fill " \
           "CmdCounter" in str(e.value)
