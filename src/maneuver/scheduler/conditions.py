"""Model conditions -> closures over the live Signals. No eval: a sequence can never run code."""

from __future__ import annotations

from collections.abc import Callable

from maneuver.model import sequence as m
from maneuver.model.signals import SIGNALS
from maneuver.record.reading import Comparison, Reading
from maneuver.record.signals import Signals


def reader(ref: m.SignalRef, sig: Signals, table=SIGNALS) -> Reading:
    """``reader()`` -> the signal's value now (record/reading.py)."""
    other = reader(ref.other, sig, table) if ref.op is not None else None
    return Reading(sig, table[ref.name].attr, ref.absolute, ref.op, other)


def compile_condition(cond: m.Condition, sig: Signals, table=SIGNALS) -> Callable[[], bool]:
    """A closure per condition; comparisons are specialised so a check costs one call (hot loop).
    ``table`` names the attributes of ``sig``: the live signals, or a step's figures (FIGURES)."""
    if isinstance(cond, m.InTolerance):  # judged on a step's figures only (a repeat until)
        return lambda: sig.bands_outside == 0
    if isinstance(cond, m.Compare) and cond.signal.op is not None:
        read, op, limit = reader(cond.signal, sig, table), cond.op, cond.value.value
        return {"<": lambda: read() < limit, "<=": lambda: read() <= limit,
                ">": lambda: read() > limit, ">=": lambda: read() >= limit}[op]
    if isinstance(cond, m.Compare):  # compiled (record/reading.py): no Python frame a control step
        return Comparison(sig, table[cond.signal.name].attr, cond.op, cond.value.value, cond.signal.absolute)
    if isinstance(cond, m.Between):
        read, lo, hi = reader(cond.signal, sig, table), cond.low.value, cond.high.value
        return lambda: lo <= read() <= hi
    if isinstance(cond, m.Not):
        inner = compile_condition(cond.term, sig, table)
        return lambda: not inner()
    parts = [compile_condition(t, sig, table) for t in cond.terms]
    if isinstance(cond, m.AllOf):
        return conjunction(parts)
    return disjunction(parts)


def conjunction(parts: list[Callable[[], bool]]) -> Callable[[], bool]:
    """f1() and f2() and ..., as nested closures: one call per term, no generator (hot loop)."""
    f = parts[0]
    for g in parts[1:]:
        f = (lambda a, b: lambda: a() and b())(f, g)
    return f


def disjunction(parts: list[Callable[[], bool]]) -> Callable[[], bool]:
    f = parts[0]
    for g in parts[1:]:
        f = (lambda a, b: lambda: a() or b())(f, g)
    return f


def describe(cond: m.Condition) -> str:
    if isinstance(cond, m.InTolerance):
        return "band_time within tolerance"
    if isinstance(cond, m.Compare):
        return f"{cond.signal.label()} {cond.op} {cond.value.text}"
    if isinstance(cond, m.Between):
        return f"{cond.signal.label()} between {cond.low.text} and {cond.high.text}"
    if isinstance(cond, m.Not):
        return f"not {_grouped(cond.term)}"
    joiner = " and " if isinstance(cond, m.AllOf) else " or "
    return joiner.join(_grouped(t) if isinstance(cond, m.AllOf) else describe(t) for t in cond.terms)


def _grouped(cond: m.Condition) -> str:
    """A condition as a term of `not` or `and`: in parentheses if it is an `or` (or an `and`)."""
    text = describe(cond)
    return f"({text})" if isinstance(cond, (m.AnyOf, m.AllOf)) else text
