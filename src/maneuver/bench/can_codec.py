"""One CAN frame's layout, compiled once from the DBC: values packed into and out of the payload.

cantools stays the source of the layout: each signal's start bit, length, sign, scale, offset and
float type come from its database, read when the bus opens. What is compiled away is cantools' work
per frame (a dictionary of names, its checks, bitstruct's formats): a frame of a fixed message is
one integer built from its signals' raw values and packed with struct. The arithmetic is cantools'
own (its conversions' formulas, in the same order), so a frame encoded here has the bytes cantools
gives it, and a decoded value is the number cantools decodes (tests/test_can_codec.py checks both
against cantools). Only little-endian, unmultiplexed messages compile; the shipped DBC has no other.
"""

from __future__ import annotations

import math
import struct

from cantools.database.conversion import BaseConversion, IdentityConversion, LinearIntegerConversion

_F32 = struct.Struct("<f")
_U32 = struct.Struct("<I")
# signal kinds: how a physical value becomes the raw one (cantools' conversions)
_IDENTITY, _INTEGER, _LINEAR = 0, 1, 2


def _f32(x: float) -> bytes:
    """IEEE single, as bitstruct packs it: beyond its range, an infinity (struct would raise)."""
    try:
        return _F32.pack(x)
    except OverflowError:
        return _F32.pack(math.copysign(math.inf, x))


class CodecError(ValueError):
    """A message this compiler does not handle (big-endian, multiplexed, container)."""


def _kind(conv) -> int:
    if isinstance(conv, IdentityConversion):
        return _IDENTITY
    return _INTEGER if isinstance(conv, LinearIntegerConversion) else _LINEAR


class FrameCodec:
    """encode(*values) -> payload bytes, decode(payload) -> values, in the order of `names`."""

    def __init__(self, message, names: tuple[str, ...] | None = None):
        if message.is_container or message.is_multiplexed():
            raise CodecError(f"{message.name}: multiplexed or container messages are not compiled")
        names = tuple(s.name for s in message.signals) if names is None else tuple(names)
        if sorted(names) != sorted(s.name for s in message.signals):
            raise CodecError(f"{message.name}: the codec's signals {names} are not the message's")
        self.message = message
        self.names = names
        self.frame_id = message.frame_id
        self.length = message.length
        self._word = struct.Struct(f"<{'Q' if message.length == 8 else f'{message.length}s'}")
        self._signals = tuple(self._compile(message.get_signal_by_name(n)) for n in names)

    @staticmethod
    def _compile(sig) -> tuple:
        if sig.byte_order != "little_endian":
            raise CodecError(f"{sig.name}: big-endian signals are not compiled")
        if sig.is_float and sig.length != 32:
            raise CodecError(f"{sig.name}: only 32-bit float signals are compiled")
        # the numeric conversion, without the value table: values go by number, never by name
        conv = BaseConversion.factory(sig.scale, sig.offset, None, sig.is_float)
        mask = (1 << sig.length) - 1
        lo, hi = (-(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1) if sig.is_signed else (0, mask)
        return (sig.name, sig.start, mask, sig.is_signed, sig.is_float, _kind(conv), conv.scale, conv.offset, lo, hi)

    def encode(self, *values) -> bytes:
        word = 0
        for v, (name, start, mask, _signed, is_float, kind, scale, offset, lo, hi) in zip(values, self._signals):
            if kind == _IDENTITY:
                raw = v if is_float else round(v)
            elif kind == _INTEGER:  # cantools: divide only when the division is not exact
                q, r = divmod(v - offset, scale)
                raw = round(q if r == 0 else (v - offset) / scale)
            else:
                raw = (v - offset) / scale
                if not is_float:
                    raw = round(raw)
            if is_float:
                raw = _U32.unpack(_f32(raw))[0]
            elif not lo <= raw <= hi:
                raise OverflowError(f"{self.message.name}.{name}: raw value {raw} out of range {lo}..{hi}")
            word |= (raw & mask) << start
        if self.length == 8:
            return self._word.pack(word)
        return word.to_bytes(self.length, "little")

    def decode(self, data: bytes) -> tuple:
        word = int.from_bytes(data, "little")
        out = []
        for _name, start, mask, signed, is_float, kind, scale, offset, _lo, hi in self._signals:
            raw = (word >> start) & mask
            if is_float:
                raw = _F32.unpack(_U32.pack(raw))[0]
            elif signed and raw > hi:
                raw -= mask + 1
            out.append(raw if kind == _IDENTITY else raw * scale + offset)
        return tuple(out)
