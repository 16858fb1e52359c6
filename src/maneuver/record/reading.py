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
