"""Issue 18 item 4: held brake pressure per wheel over CAN (BRAKE_HOLD in the DBC), so that
`set brake` works on a CAN bench as on the virtual 4x4 one. Both ends on python-can's `virtual`
bus, the dyno peer in a thread (tests/test_can.py)."""

from __future__ import annotations

from pathlib import Path

import can
import pytest

from maneuver.bench import can_protocol as cp
from maneuver.errors import SourceErrors
from maneuver.scheduler.runner import RunOptions, Runner

from conftest import plan_from_text
from test_can import lab_for, patient, peer_on_virtual_bus, run_over_can
from test_four_wheels import BLOCK

ROOT = Path(__file__).resolve().parent.parent
SUV = ROOT / "vehicles" / "awd_suv_ev.toml"


def test_the_brake_hold_frame_carries_four_pressures():
    proto = cp.Protocol(cp.dbc_path("dyno.dbc"), rollers=4)
    msg = proto.brake_hold_frame([1.0, 0.0, 0.25, 2.0], 3)
    m, v = proto.decode(msg)
    assert m.name == "BRAKE_HOLD" and msg.arbitration_id == 770
    assert [v[f"Pressure{w}"] for w in ("FL", "FR", "RL", "RR")] == [1.0, 0.0, 0.25, 1.0]  # clamped to 1
    assert v["AliveCounter"] == 3


def test_a_blocked_wheel_over_can_stops_its_roller_only(tmp_path):
    plan = patient(plan_from_text(BLOCK.format(bench="can_4x4"), tmp_path, vehicle=SUV, lab=lab_for(tmp_path)))
    with peer_on_virtual_bus(plan) as (bus, peer):
        res, bench = run_over_can(plan, bus)
        held = list(peer.vb.car.extra_brake)
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]
    assert held == [0.0, 0.0, 1.0, 0.0]  # fl, fr, rl, rr: the rear left held by the peer's car
    assert bench.frames["unknown"] == 0
    (tmp_path / "v").mkdir()
    ref = Runner(plan_from_text(BLOCK.format(bench="awd_4x4"), tmp_path / "v", vehicle=SUV),
                 RunOptions(noise=True)).run()
    for a, b in zip(res.steps[0].criteria, ref.steps[0].criteria):
        assert a.verdict == b.verdict == "passed"
        assert a.actual == pytest.approx(b.actual, rel=0.02, abs=0.05), a.name


def test_set_brake_on_a_single_axle_can_bench_is_still_refused(tmp_path):
    with pytest.raises(SourceErrors) as e:
        plan_from_text(BLOCK.format(bench="can_2wd"), tmp_path, vehicle=SUV, lab=lab_for(tmp_path))
    assert "brake" in str(e.value)
