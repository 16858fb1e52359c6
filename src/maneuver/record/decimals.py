"""A recorded row's numbers as fixed-point decimals: what Python's "%.3f" % x gives, digit for digit,
written into one buffer in C when this module is compiled (the recorder's row was the runner's
largest single cost a control step: docs/performance.md).

Python's "%.Nf" is the exact binary value rounded to N decimals, a tie to the even digit. The compiled
path computes that exactly in doubles: x * 10**N is `hi + lo` exactly (Dekker's product: `hi` the
rounded product, `lo` its error, no fused multiply-add: setup.py compiles with -ffp-contract=off), and
since |lo| is below half an ulp of `hi`, only a `hi` whose fraction is exactly one half needs `lo` to
decide. It takes a finite float with |x| * 10**N below 2**52 and N <= 9; anything else (an int, NaN, an
infinity, a huge value) is formatted by Python. Interpreted, the row is Python's formatting throughout.
tests/test_decimals.py holds the compiled rows to Python's on ties, near-ties and random doubles.
"""

from __future__ import annotations

import math
from importlib.machinery import EXTENSION_SUFFIXES

_SPLIT = 134217729.0  # 2**27 + 1: Veltkamp's split of a double into two halves of 26 bits
_FAST_LIMIT = 4503599627370496.0  # 2**52: below it a double's fraction is exact
_POW10 = (1.0, 10.0, 100.0, 1000.0, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9)
_BUFFER = 4096  # bytes of a row built in C; a longer row is formatted by Python


def _product_error(a: float, b: float, hi: float) -> float:
    """The exact error of hi = fl(a * b): a * b = hi + the result (Dekker; no overflow for |a|, |b| < 2**500)."""
    c = _SPLIT * a
    a_hi = c - (c - a)
    a_lo = a - a_hi
    c = _SPLIT * b
    b_hi = c - (c - b)
    b_lo = b - b_hi
    return ((a_hi * b_hi - hi) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo


def _rounded(a: float, scale: float) -> float:
    """a * scale (a >= 0, the product below 2**52) rounded to an integer, a tie to the even one, exactly."""
    hi = a * scale
    n = math.floor(hi)
    frac = hi - n
    if frac > 0.5:
        return n + 1.0
    if frac == 0.5:
        lo = _product_error(a, scale, hi)
        if lo > 0.0 or (lo == 0.0 and math.fmod(n, 2.0) == 1.0):
            return n + 1.0
    return n


def row_formatter(places: tuple):
    """-> f(values) -> one CSV row: each value with its number of decimals (`places`; a negative one:
    as "%s"), comma-separated, then a newline. Interpreted, one Python format string for the row."""
    places = tuple(places)
    columns = tuple("%s" if p < 0 else f"%.{p}f" for p in places)  # each column's Python format
    python = (",".join(columns) + "\n").__mod__
    if not COMPILED:
        return python
    out = bytearray(_BUFFER)  # this formatter's own (a "%s" of an object may run Python code, and a thread)
    return lambda values: _c_row(values, places, columns, python, out)


def _c_row(values: tuple, places: tuple, columns: tuple, python, buf: bytearray) -> str:
    """The compiled row: digits written into `buf` (only run compiled). A value the exact path does not
    take is formatted by its column's Python format; a row that does not fit (or has another number of
    values than columns: Python's error) by `python`."""
    n = len(places)
    if len(values) != n:
        return python(values)
    at = 0
    for i in range(n):
        if at > _BUFFER - 64:  # no room for one more number
            return python(values)
        if i:
            buf[at] = 44  # ","
            at += 1
        v = values[i]
        p = places[i]
        if 0 <= p <= 9 and isinstance(v, float):
            x = v
            a = math.fabs(x)
            scale = _POW10[p]
            if a * scale < _FAST_LIMIT:  # (not NaN, an infinity or a value too large for the exact path)
                if math.copysign(1.0, x) < 0.0:  # Python keeps the sign of a value that rounds to zero
                    buf[at] = 45  # "-"
                    at += 1
                at = _digits(buf, at, int(_rounded(a, scale)), p)
                continue
        at = _copy(buf, at, columns[i] % (v,))
        if at < 0:
            return python(values)
    buf[at] = 10  # "\n"
    return buf[:at + 1].decode("utf-8")


def _digits(out, at: int, digits: int, places: int) -> int:
    """`digits` (>= 0) written with a decimal point before its last `places` digits; -> the new end."""
    width = 1
    rest = digits // 10
    while rest:
        width += 1
        rest //= 10
    if width <= places:  # at least one digit before the point
        width = places + 1
    end = at + width + (1 if places else 0)
    i = end - 1
    k = 0
    while k < width:
        if places and k == places:
            out[i] = 46  # "."
            i -= 1
        out[i] = 48 + digits % 10
        digits //= 10
        i -= 1
        k += 1
    return end


def _copy(out, at: int, text: str) -> int:
    """Python's own formatting of one value copied in; -> the new end, or -1 if it does not fit."""
    data = text.encode("utf-8")  # ("%s" of a str may be any text)
    if at + len(data) > _BUFFER - 2:
        return -1
    for j in range(len(data)):
        out[at + j] = data[j]
    return at + len(data)


COMPILED = __file__.endswith(tuple(EXTENSION_SUFFIXES))  # this module's own binary runs (not a .py or .pyc)
