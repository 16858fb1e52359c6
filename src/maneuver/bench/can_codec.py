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


# The fast path's bounds, within which its doubles hold every number exactly (below 2**53): a signal
# of at most _FAST_BITS bits, an integer scale or offset of at most _FAST_FACTOR, a value given as an int
# of at most _FAST_INT; anything else takes the general path.
_FAST_BITS = 32
_FAST_FACTOR = 1 << 20
_FAST_INT = 1 << 40
_FAST_X = float(_FAST_INT)
_MAX_SIGNALS = 64  # a classic frame's 64 bits: the size of the fast path's tables


def _filled(x) -> list:
    """A fast-path table: one entry a possible signal."""
    return [x] * _MAX_SIGNALS


def _fast_signal(sig: tuple, frame_bits: int) -> bool:
    """Whether the fast path takes a signal (its tuple from _compile): at most 32 bits, within the frame
    (a DBC read without cantools' strict checks may place one beyond it: C shifts past 63 bits are
    undefined), and an integer scale or offset of at most _FAST_FACTOR (any float one)."""
    _name, start, mask, _signed, _is_float, _kind, scale, offset, _lo, _hi = sig
    return mask.bit_length() <= _FAST_BITS and 0 <= start and start + mask.bit_length() <= frame_bits and \
        scale != 0 and all(isinstance(x, float) or abs(x) <= _FAST_FACTOR for x in (scale, offset))


def _round_half_even(x: float) -> float:
    """Python's round(x) for a finite double of magnitude below 2**52, as a double: floor, then up past
    the half, and at the half to the even one (x - floor(x) is exact there)."""
    r = math.floor(x)
    d = x - r
    if d > 0.5 or (d == 0.5 and r % 2 != 0):
        r += 1
    return r


class FrameCodec:
    """encode(*values) -> payload bytes, decode(payload) -> values, in the order of `names`.

    Two paths, one arithmetic: the general one walks the signals' tuples with Python numbers; the fast
    one (compiled, a table of C numbers per signal) takes a frame whose signals are all at most 32 bits
    with float scales and offsets or integer ones of at most 2**20, and values that are floats or ints of
    at most 2**40: all exact in a double. A value it does not
    take (a big int, NaN or an infinity for an integer signal, one out of its range) goes the general
    way, which gives cantools' refusal with its message."""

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
        self._tables(self._signals)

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

    def _tables(self, signals: tuple) -> None:
        """The fast path's tables (C arrays compiled, lists interpreted), and whether it may be taken."""
        self._n = n = len(signals)
        # (compiled, each list is copied into its C array); `fast`: whether the fast path takes this frame
        self._start, self._kind, self._mask, self._hi_i = _filled(0), _filled(0), _filled(0), _filled(0)
        self._signed, self._float, self._int_scale = _filled(False), _filled(False), _filled(False)
        self._scale, self._offset, self._lo, self._hi = _filled(0.0), _filled(0.0), _filled(0.0), _filled(0.0)
        self.fast = self.length <= 8 and n <= _MAX_SIGNALS and all(_fast_signal(s, 8 * self.length) for s in signals)
        if not self.fast:
            return
        for i, (_name, start, mask, signed, is_float, kind, scale, offset, lo, hi) in enumerate(signals):
            self._start[i] = start
            self._mask[i] = mask
            self._signed[i] = signed
            self._float[i] = is_float
            self._kind[i] = kind
            self._scale[i] = float(scale)
            self._offset[i] = float(offset)
            self._int_scale[i] = isinstance(scale, int)
            self._lo[i] = float(lo)
            self._hi[i] = float(hi)
            self._hi_i[i] = hi

    def encode(self, *values) -> bytes:
        return self.encode_values(values)

    def encode_values(self, values: tuple) -> bytes:
        """encode(*values), the values in a tuple."""
        if not self.fast:
            return self._encode_any(values)
        n = min(len(values), self._n)  # as zip: extra values are ignored, missing ones stay 0
        word = 0
        for i in range(n):
            v = values[i]
            if not (isinstance(v, float) or (isinstance(v, int) and -_FAST_INT <= v <= _FAST_INT)):
                return self._encode_any(values)
            x = float(v)
            kind = self._kind[i]
            if kind != _IDENTITY:  # (cantools' divmod of an integer conversion rounds as this does)
                x = (x - self._offset[i]) / self._scale[i]
            if self._float[i]:
                bits = _U32.unpack(_f32(x))[0]
            else:
                if not (-_FAST_X <= x <= _FAST_X):  # NaN, an infinity, or far out: the general path says so
                    return self._encode_any(values)
                x = _round_half_even(x)
                if not self._lo[i] <= x <= self._hi[i]:
                    return self._encode_any(values)
                bits = int(x)
            word |= (bits & self._mask[i]) << self._start[i]
        return self._pack(word)

    def _pack(self, word) -> bytes:
        if self.length == 8:
            return self._word.pack(word)
        return int(word).to_bytes(self.length, "little")

    def _encode_any(self, values: tuple) -> bytes:
        """Any values: Python's numbers throughout (the reference the fast path keeps to)."""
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
        return self._pack(word)

    def decode(self, data: bytes) -> tuple:
        if not self.fast or len(data) > 8:
            return self._decode_any(data)
        word = int.from_bytes(data, "little")
        out = []
        for i in range(self._n):
            bits = (word >> self._start[i]) & self._mask[i]
            if self._float[i]:
                x = _F32.unpack(_U32.pack(bits))[0]
                out.append(x if self._kind[i] == _IDENTITY else x * self._scale[i] + self._offset[i])
                continue
            raw = bits
            if self._signed[i] and raw > self._hi_i[i]:
                raw -= int(self._mask[i]) + 1
            if self._kind[i] == _IDENTITY:
                out.append(raw)
            elif self._kind[i] == _INTEGER:  # an int scale and offset: an int, as cantools gives it
                out.append(int(raw * self._scale[i] + self._offset[i]))
            elif self._int_scale[i]:  # int * int is exact, then the float offset
                out.append(float(raw * int(self._scale[i])) + self._offset[i])
            else:
                out.append(raw * self._scale[i] + self._offset[i])
        return tuple(out)

    def _decode_any(self, data: bytes) -> tuple:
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
