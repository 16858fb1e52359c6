"""A signal's value in the live record: the signal, its absolute value, or the difference or ratio
of two signals, as checks, monitors and conditions read it each control step.

Compiled with reading.pxd's C types (the per-step path: docs/performance.md); interpreted, the same
values. A value keeps its Python type (a gear is an int), so results read as before.
"""

from __future__ import annotations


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


class Bound:
    """``bound()`` -> whether `scale` times a signal (its absolute value, with `absolute`) is at most
    `limit`: the bench's speed limit and the safety layer's lowest thresholds, looked at every control
    step (all_hold), in C doubles when compiled (the same IEEE arithmetic as Python's floats) for a
    signal that is a float, as Python compares for any other. `limit` is a float. value() is the scaled
    value as Python computes it, for the message of a limit passed."""

    def __init__(self, sig, attr: str, limit: float, scale: float = 1.0, absolute: bool = False):
        self.sig = sig
        self.attr = attr
        self.limit = limit
        self.scale = scale
        self.absolute = absolute

    def value(self):
        x = getattr(self.sig, self.attr)
        if self.absolute:
            x = abs(x)
        return x * self.scale if self.scale != 1.0 else x

    def holds(self) -> bool:
        v = getattr(self.sig, self.attr)
        if not isinstance(v, float):  # an int (exact against the limit, however large) or anything else
            return self.value() <= self.limit
        x = v
        if self.absolute:
            x = abs(x)
        if self.scale != 1.0:
            x = x * self.scale
        return x <= self.limit

    def __call__(self) -> bool:
        return self.holds()


_OPS = ("<", "<=", ">", ">=")


class Comparison:
    """``comparison()`` -> whether a signal (its absolute value, with `absolute`) compares with
    `limit` by `op` ("<", "<=", ">", ">="): a monitor's or a statement's `until` condition, looked at
    every control step. In C doubles when compiled where the signal and the limit are floats (the same
    IEEE comparison as Python's, NaN comparing false), as Python compares for anything else."""

    def __init__(self, sig, attr: str, op: str, limit, absolute: bool = False):
        self.sig, self.attr, self.limit, self.absolute = sig, attr, limit, absolute
        self.op = _OPS.index(op)
        self._float_limit = isinstance(limit, float)
        self._limit = limit if self._float_limit else 0.0

    def holds(self) -> bool:
        v = getattr(self.sig, self.attr)
        if self.absolute:
            v = abs(v)
        op = self.op
        if self._float_limit and isinstance(v, float):
            x, f = v, self._limit
            return x < f if op == 0 else x <= f if op == 1 else x > f if op == 2 else x >= f
        lim = self.limit
        return v < lim if op == 0 else v <= lim if op == 1 else v > lim if op == 2 else v >= lim

    def __call__(self) -> bool:
        return self.holds()


class MaxBound:
    """``bound()`` -> whether the largest of a sequence (a per-wheel bench's roller speeds, the
    attribute `attr` of `obj`) is at most `limit` (a float): in C doubles when compiled where the
    largest is a float, as Python compares for anything else."""

    def __init__(self, obj, attr: str, limit: float):
        self.obj, self.attr, self.limit = obj, attr, limit

    def holds(self) -> bool:
        most = max(getattr(self.obj, self.attr))
        if not isinstance(most, float):  # an int (exact against the limit, however large) or anything else
            return most <= self.limit
        x = most
        return x <= self.limit

    def __call__(self) -> bool:
        return self.holds()


def all_hold(terms: tuple) -> bool:
    """Whether every term holds, each looked at in order up to the first that does not: a Bound, a
    Comparison or a MaxBound in C, any other term (a monitor's compound condition) called."""
    for term in terms:
        if isinstance(term, Bound):
            bound = term
            if not bound.holds():
                return False
        elif isinstance(term, Comparison):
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
