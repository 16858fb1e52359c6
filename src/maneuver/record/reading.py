"""A signal's value in the live record: the signal, its absolute value, or the difference or ratio
of two signals, as checks, monitors and conditions read it each control step.

Compiled with reading.pxd's C types (the per-step path: docs/performance.md); interpreted, the same
values. A value keeps its Python type (a gear is an int), so results read as before.
"""

from __future__ import annotations

import math


class Reading:
    """``reading()`` -> the value now. `attr`: the attribute of `sig` (a Signals record, or a step's
    figures); `op` "-" or "/" with `other` another Reading: the difference or the ratio (infinite
    where the other is zero)."""

    def __init__(self, sig, attr: str, absolute: bool, op: str | None = None, other: Reading | None = None):
        self.sig = sig
        self.attr = attr
        self.absolute = absolute
        self.ratio = op == "/"
        self.other = other

    def value(self):
        x = getattr(self.sig, self.attr)
        if self.absolute:
            x = abs(x)
        other = self.other
        if other is None:
            return x
        o = other.value()
        if self.ratio:
            return x / o if o != 0.0 else float("inf")
        return x - o

    def __call__(self):
        return self.value()


_OPS = ("<", "<=", ">", ">=")


class Comparison:
    """``comparison()`` -> whether `scale` times a signal (its absolute value, with `absolute`)
    compares with `limit` by `op` ("<", "<=", ">", ">="): a monitor's or a statement's `until`
    condition, the bench's speed limit and the safety layer's lowest thresholds (Bound), looked at
    every control step (all_hold). In C doubles when compiled where the signal and the limit are floats
    (the same IEEE arithmetic and comparison as Python's, NaN comparing false), as Python computes and
    compares for anything else (an int exact against the limit, however large). value() is the scaled
    value as Python computes it, for the message of a limit passed."""

    def __init__(self, sig, attr: str, op: str, limit, absolute: bool = False, scale: float = 1.0):
        self.sig, self.attr, self.limit, self.absolute, self.scale = sig, attr, limit, absolute, scale
        self.op = _OPS.index(op)
        self._float_limit = isinstance(limit, float)
        self._limit = limit if self._float_limit else 0.0

    def value(self):
        x = getattr(self.sig, self.attr)
        if self.absolute:
            x = abs(x)
        return x * self.scale if self.scale != 1.0 else x

    def holds(self) -> bool:
        v = getattr(self.sig, self.attr)
        op = self.op
        if self._float_limit and isinstance(v, float):
            x, f = v, self._limit
            if self.absolute:
                x = abs(x)
            if self.scale != 1.0:
                x = x * self.scale
            return x < f if op == 0 else x <= f if op == 1 else x > f if op == 2 else x >= f
        w, lim = self.value(), self.limit
        return w < lim if op == 0 else w <= lim if op == 1 else w > lim if op == 2 else w >= lim

    def __call__(self) -> bool:
        return self.holds()


class Bound(Comparison):
    """A Comparison `scale * signal <= limit`: the bench's speed limit and the safety layer's lowest
    thresholds. The limit is taken as a float (a threshold written `150` in a bench file too), so a float
    signal is decided in C."""

    def __init__(self, sig, attr: str, limit: float, scale: float = 1.0, absolute: bool = False):
        super().__init__(sig, attr, "<=", float(limit), absolute, scale)


class MaxBound:
    """``bound()`` -> whether the largest of a sequence (a per-wheel bench's roller speeds, the
    attribute `attr` of `obj`) is at most `limit` (a float): the largest of a list of floats found and
    compared in C doubles when compiled, of anything else by max() and Python's comparison."""

    def __init__(self, obj, attr: str, limit: float):
        self.obj, self.attr, self.limit = obj, attr, limit

    def holds(self) -> bool:
        values = getattr(self.obj, self.attr)
        if type(values) is list and len(values) > 0:
            x = _float_max(values)  # a list of floats: its largest in C; NaN: max() decides
            if x == x:
                return x <= self.limit
        return max(values) <= self.limit  # (an int exact against the limit, however large)

    def __call__(self) -> bool:
        return self.holds()


def _float_max(values: list) -> float:
    """max(values) of a non-empty list of floats, or NaN if one is not a float or is NaN (the caller then
    asks max() itself)."""
    item = values[0]
    if type(item) is not float:
        return math.nan
    x = item
    if x != x:
        return math.nan
    for i in range(1, len(values)):
        item = values[i]
        if type(item) is not float:
            return math.nan
        y = item
        if y > x:
            x = y
        elif y != y:
            return math.nan
    return x


def all_hold(terms: tuple) -> bool:
    """Whether every term holds, each looked at in order up to the first that does not: a Comparison
    (a Bound too) or a MaxBound in C, any other term (a monitor's compound condition) called."""
    for term in terms:
        if isinstance(term, Comparison):
            comparison = term
            if not comparison.holds():
                return False
        elif isinstance(term, MaxBound):
            most = term
            if not most.holds():
                return False
        elif not term():
            return False
    return True
