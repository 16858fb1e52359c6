"""The compiled CAN codecs (bench/can_codec.py) give cantools' bytes and cantools' values.

cantools is the reference: every message of the shipped DBC, encoded from values across and beyond
its signals' ranges, must give the payload cantools' encode gives (or the same refusal), and every
payload must decode to the numbers (and types) cantools' decode gives.
"""

from __future__ import annotations

import math
import random
import struct
from pathlib import Path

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
    codecs = proto.cmd_codec + proto.meas_codec + [proto.status_codec, proto.robot_codec, proto.vehicle_codec]
    assert all(c.fast for c in codecs)  # every fixed frame of a step takes the fast path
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


# A DBC of the layouts the shipped one does not have: integer and real scales and offsets, a real
# offset on an integer scale, signed and unsigned, a float signal with a scale, a 40-bit signal (the
# general path), a frame shorter than 8 bytes.
ODD_DBC = """VERSION ""
BU_: A
BO_ 256 ODD: 8 A
 SG_ IntLin : 0|8@1+ (2,1) [1|511] "" A
 SG_ RealLin : 8|12@1- (0.5,-40) [-1064|983.5] "" A
 SG_ IntScaleRealOffset : 20|10@1+ (2,0.5) [0.5|2046.5] "" A
 SG_ Ident : 30|8@1- (1,0) [-128|127] "" A
 SG_ Flag : 38|1@1+ (1,0) [0|1] "" A
 SG_ Neg : 39|9@1- (-3,7) [-761|775] "" A
 SG_ Gap : 48|16@1+ (0.001,0) [0|65.535] "" A
BO_ 257 FLOATY: 8 A
 SG_ Scaled : 0|32@1- (2,0.25) [-1e30|1e30] "" A
 SG_ Small : 32|16@1+ (1,0) [0|65535] "" A
BO_ 258 WIDE: 8 A
 SG_ Wide : 0|40@1+ (1,0) [0|1099511627775] "" A
 SG_ Tail : 40|24@1- (0.25,0) [-2097152|2097151.75] "" A
BO_ 259 SHORT: 3 A
 SG_ A : 0|5@1+ (1,0) [0|31] "" A
 SG_ B : 5|19@1- (0.01,-1) [-2622.44|2620.43] "" A
SIG_VALTYPE_ 257 Scaled : 1;
"""


def odd_values(message, rng: random.Random) -> list:
    out = []
    for s in message.signals:
        lo, hi = s.minimum, s.maximum
        pick = rng.random()
        if pick < 0.05:
            v = rng.choice([math.nan, math.inf, -math.inf, 2 ** 60, -(2 ** 45), True])
        elif pick < 0.15:
            v = rng.choice([lo, hi, 0, 0.5, -0.5, 2.5, 1.5])
        elif pick < 0.25:
            v = hi + (hi - lo) * rng.random()
        elif pick < 0.5:
            v = rng.randint(int(math.ceil(lo)), int(math.floor(hi)))
        else:
            v = rng.uniform(lo, hi)
        out.append(v)
    return out


@pytest.mark.parametrize("name", ["ODD", "FLOATY", "WIDE", "SHORT"])
def test_the_fast_and_the_general_path_give_cantools_bytes_and_values(name):
    """Both paths of a codec (compiled: the C table and Python's numbers) against cantools, on layouts and
    values the shipped DBC does not have; the fast path must hand what it cannot take to the general one."""
    message = cantools.database.load_string(ODD_DBC, "dbc").get_message_by_name(name)
    for codec in (FrameCodec(message), interpreted().FrameCodec(message)):
        assert codec.fast == (name != "WIDE")  # more than 32 bits: the general path only
        _both_paths_against_cantools(name, message, codec)


def interpreted():
    """can_codec.py itself, interpreted (beside the compiled module it is when built)."""
    import importlib.util

    from maneuver.bench import can_codec

    spec = importlib.util.spec_from_file_location("can_codec_interpreted", Path(can_codec.__file__).with_name("can_codec.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _both_paths_against_cantools(name, message, codec):
    rng = random.Random(name)
    for _ in range(3000):
        vals = odd_values(message, rng)
        ref = outcome(lambda: message.encode(dict(zip(codec.names, vals)), strict=False))
        general = outcome(lambda: codec._encode_any(tuple(vals)))
        assert outcome(lambda: codec.encode(*vals)) == general, (name, vals)  # the same bytes, or the same refusal
        # cantools' bytes, or a refusal too (of its own kind: it converts every value before it checks a range)
        assert general == ref or (isinstance(general, str) and isinstance(ref, str)), (name, vals)
        if isinstance(ref, str):
            continue
        decoded = message.decode(ref, decode_choices=False)
        want = [(decoded[n], type(decoded[n])) for n in codec.names]
        for got in (codec.decode(ref), codec._decode_any(ref)):
            assert [(v, type(v)) for v in got] == want or all(
                (math.isnan(v) and math.isnan(w)) or v == w for v, (w, _t) in zip(got, want)), (name, vals)
    # values given as numpy numbers, and a payload as a bytearray, take the same way
    import numpy as np

    vals = odd_values(message, random.Random(1))
    clean = [0 if isinstance(v, float) and not math.isfinite(v) else v for v in vals]
    ref = outcome(lambda: message.encode(dict(zip(codec.names, clean)), strict=False))
    if not isinstance(ref, str):
        assert codec.encode(*[np.float64(v) if isinstance(v, float) else v for v in clean]) == ref
        assert codec.decode(bytearray(ref)) == codec.decode(ref)


def test_a_negative_scale_decodes_zero_as_cantools_does_compiled_or_not():
    """A zero raw value with a negative scale: 0 * -0.5 is -0.0, and + the offset 0 is 0.0 (Cython 3.3
    compiled `-0.0 + 0` as -0.0: pyproject.toml keeps Cython below 3.3). Both paths, both builds."""
    dbc = 'VERSION ""\nBU_: X\nBO_ 100 M: 8 X\n SG_ A : 0|8@1+ (-0.5,0) [-127.5|0] "" X\n' \
          ' SG_ W : 8|40@1+ (-0.25,0) [-274877906943.75|0] "" X\n'
    message = cantools.database.load_string(dbc, "dbc").get_message_by_name("M")
    want = message.decode(bytes(8), decode_choices=False)
    assert math.copysign(1.0, want["A"]) == 1.0
    for module in (__import__("maneuver.bench.can_codec", fromlist=["FrameCodec"]), interpreted()):
        codec = module.FrameCodec(message)
        for got in (codec.decode(bytes(8)), codec._decode_any(bytes(8)), codec._decode_any(bytes(9))):
            assert [math.copysign(1.0, v) for v in got] == [1.0, 1.0], (module.__name__, got)


def test_a_signal_placed_beyond_its_frame_takes_the_general_path():
    """cantools reads such a DBC only when told not to be strict; the fast path's C shifts would wrap."""
    dbc = 'VERSION ""\nBU_: X\nBO_ 100 M: 8 X\n SG_ A : 70|8@1+ (1,0) [0|255] "" X\n SG_ B : 0|8@1+ (1,0) [0|255] "" X\n'
    message = cantools.database.load_string(dbc, "dbc", strict=False).get_message_by_name("M")
    for module in (__import__("maneuver.bench.can_codec", fromlist=["FrameCodec"]), interpreted()):
        codec = module.FrameCodec(message)
        assert not codec.fast
        data = bytes(range(1, 9))
        assert codec.decode(data) == codec._decode_any(data)
        with pytest.raises(struct.error):  # a payload too wide for its frame, as before
            codec.encode(1, 2)
