"""The compiled CAN codecs (bench/can_codec.py) give cantools' bytes and cantools' values.

cantools is the reference: every message of the shipped DBC, encoded from values across and beyond
its signals' ranges, must give the payload cantools' encode gives (or the same refusal), and every
payload must decode to the numbers (and types) cantools' decode gives.
"""

from __future__ import annotations

import math
import random

import can
import cantools
import pytest

from maneuver.bench import can_protocol as cp
from maneuver.bench.can_codec import CodecError, FrameCodec

DB = cantools.database.load_file(str(cp.dbc_path("dyno.dbc")))


def values_for(message, rng: random.Random) -> list[float]:
    out = []
    for s in message.signals:
        lo, hi = s.minimum, s.maximum
        pick = rng.random()
        if pick < 0.1:
            v = rng.choice([lo, hi, 0])  # the edges of the range
        elif pick < 0.15:
            v = hi + (hi - lo) * rng.random()  # beyond it: cantools refuses an integer signal's overflow
        elif s.scale == 1 and not s.is_float:
            v = rng.randint(int(lo), int(hi))
        else:
            v = rng.uniform(lo, hi)
        out.append(v)
    return out


def outcome(fn):
    try:
        return fn()
    except (OverflowError, ValueError) as e:
        return type(e).__name__


@pytest.mark.parametrize("name", [m.name for m in DB.messages])
def test_a_compiled_frame_has_the_bytes_and_values_cantools_gives(name):
    message = DB.get_message_by_name(name)
    codec = FrameCodec(message)
    rng = random.Random(name)
    refused = 0
    for _ in range(1500):
        vals = values_for(message, rng)
        ref = outcome(lambda: message.encode(dict(zip(codec.names, vals)), strict=False))
        assert outcome(lambda: codec.encode(*vals)) == ref, (name, vals)
        if isinstance(ref, str):
            refused += 1
            continue
        decoded = message.decode(ref, decode_choices=False)
        mine = codec.decode(ref)
        assert [(decoded[n], type(decoded[n])) for n in codec.names] == [(v, type(v)) for v in mine]
    assert refused < 1500 * 0.5  # most draws encode: the comparison covered the payloads


def test_an_ieee_float_signal_carries_nan_and_infinities_as_cantools_does():
    message = DB.get_message_by_name("DYNO_MEAS_0")
    codec = FrameCodec(message, cp.MEAS_SIGNALS)
    for cell in (math.nan, math.inf, -math.inf, 1e40, -1e40, 29999.9):
        ref = message.encode({"LoadCell": cell, "RollerSpeed": 12.5, "AliveCounter": 7, "Saturated": 1,
                              "CmdCounter": 6}, strict=False)
        assert codec.encode(cell, 12.5, 7, 1, 6) == ref
        got, want = codec.decode(ref)[0], message.decode(ref)["LoadCell"]
        assert (math.isnan(got) and math.isnan(want)) or got == want


def test_the_codecs_signal_order_is_the_callers():
    message = DB.get_message_by_name("HOST_CMD_0")
    codec = FrameCodec(message, cp.CMD_SIGNALS)
    values = {"SetSpeed": 27.7777, "SetAccel": -1.25, "SetForce": -350.5, "Mode": 2, "Gear": 3, "AliveCounter": 9,
              "EStop": 1}
    data = codec.encode(*(values[n] for n in cp.CMD_SIGNALS))
    assert data == message.encode(values, strict=False)
    assert dict(zip(cp.CMD_SIGNALS, codec.decode(data))) == message.decode(data, decode_choices=False)
    with pytest.raises(CodecError):
        FrameCodec(message, ("SetSpeed", "Mode"))


def test_the_protocols_frames_and_their_kinds():
    proto = cp.Protocol(cp.dbc_path("dyno.dbc"), rollers=2)
    cmd = proto.command(1, cp.MODE_SPEED, 30.0, 0.5, 0.0, 2, 17, False)
    assert cmd.arbitration_id == proto.cmd[1].frame_id
    tag, roller, codec = proto.known(cmd)
    assert (tag, roller) == (cp.CMD, 1)
    assert codec.decode(cmd.data) == pytest.approx((30.0, 0.5, 0.0, 1, 2, 1, 0))
    status = proto.status_frame(True, cp.FAULT_DRIVE, False, True, cp.MODE_FORCE, 3)
    assert proto.known(status)[0] == cp.STATUS
    assert proto.status_codec.decode(status.data) == (1, 1, 0, 1, 2, 3, cp.FAULT_DRIVE)
    # a roller this bench does not have is a message of the DBC, but not one of its fixed frames
    meas3 = proto.db.get_message_by_name("DYNO_MEAS_3").frame_id
    assert proto.known(can.Message(arbitration_id=meas3, data=bytes(8), is_extended_id=False))[0] == cp.OTHER
    assert proto.known(can.Message(arbitration_id=meas3, data=bytes(8), is_extended_id=True)) is None
    assert proto.known(can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False)) is None
    with pytest.raises(ValueError, match="DYNO_MEAS_0 with 3 bytes, the DBC says 8"):
        proto.known(can.Message(arbitration_id=proto.meas[0].frame_id, data=bytes(3), is_extended_id=False))


def test_udp_multicast_buses_on_two_groups_do_not_hear_each_other():
    from types import SimpleNamespace

    a_group = f"239.77.{random.randrange(1, 250)}.{random.randrange(1, 250)}"
    b_group = a_group.rsplit(".", 1)[0] + f".{(int(a_group.rsplit('.', 1)[1]) % 249) + 1}"
    buses = [cp.open_bus(SimpleNamespace(interface="udp_multicast", channel=g, bitrate=None, port=None))
             for g in (a_group, b_group, a_group)]
    try:
        buses[0].send(can.Message(arbitration_id=0x200, data=bytes(8), is_extended_id=False))
        assert buses[2].recv(2.0) is not None  # the same group hears it
        assert buses[1].recv(0.3) is None  # another group on the same port does not
    finally:
        for b in buses:
            b.shutdown()
