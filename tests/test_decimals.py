"""The recorder's rows (record/decimals.py): compiled, each number must be the digits Python's "%.Nf"
gives, on exact ties, on the doubles either side of a tie, at the edge of the exact path, and on random
doubles; interpreted it is Python's own formatting."""

from __future__ import annotations

import math
import random

import pytest

from maneuver import hot_loop
from maneuver.record import decimals

PLACES = (3, 5, 5, 3, 3, 6, -1, 5, 3, 3, 3, 1, 0, 9, 2, 4, 7, 8)


def python_row(values, places=PLACES) -> str:
    return ",".join("%s" % (v,) if p < 0 else "%.*f" % (p, v) for v, p in zip(values, places)) + "\n"


def near_tie(rng: random.Random, p: int) -> float:
    """A double at, or one or two ulps from, a decimal tie at p places (or a random one)."""
    x = (rng.randint(0, 10 ** rng.randint(0, 12)) + 0.5) / 10 ** p
    for _ in range(rng.choice([0, 0, 1, 2])):
        x = math.nextafter(x, rng.choice([math.inf, -math.inf]))
    return x if rng.random() < 0.5 else -x


SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 0.5, 1.5, 2.5, -2.5, 0.125, 0.375, 0.0005, 0.0015, 1e15, 4.5e12,
           4503599627370495.5, 4503599627370496.0, 2.0 ** 52 / 1000, math.nextafter(2.0 ** 52 / 1000, 0.0), 1e300,
           -1e300, math.inf, -math.inf, math.nan, -math.nan, 7, -3, True, None, "text", 2 ** 70, "Kraftstoß"]


def value(rng: random.Random, p: int):
    c = rng.random()
    if p < 0:
        return rng.choice([0, 3, -1, 12, 2.0, None, "Gang 3 ü", 2 ** 70])
    if c < 0.35:
        return near_tie(rng, p)
    if c < 0.45:
        return rng.choice(SPECIAL)
    if c < 0.7:
        return rng.uniform(-1.0, 1.0) * 10.0 ** rng.randint(-14, 17)
    return rng.uniform(-5000.0, 5000.0)


def test_a_row_has_the_digits_python_gives():
    fmt = decimals.row_formatter(PLACES)
    rng = random.Random(16)
    for _ in range(40_000):
        values = tuple(value(rng, p) for p in PLACES)
        assert outcome(fmt, values) == outcome(python_row, values), values


def outcome(row, values):
    try:
        return row(values)
    except TypeError as e:  # not a number where one is wanted: Python's refusal, the same
        return str(e)


def test_the_row_is_compiled_where_the_hot_loop_is():
    assert decimals.COMPILED == hot_loop.is_compiled("maneuver.record.decimals")


@pytest.mark.parametrize("p", range(10))
def test_every_tie_of_a_few_digits_rounds_to_even_as_python_does(p):
    fmt = decimals.row_formatter((p,))
    for k in range(0, 20_000, 7):
        for x in ((k + 0.5) / 10 ** p, k / 10 ** p, -(k + 0.5) / 10 ** p):
            for y in (x, math.nextafter(x, math.inf), math.nextafter(x, -math.inf)):
                assert fmt((y,)) == "%.*f\n" % (p, y), (p, y)


def test_a_row_too_long_for_the_buffer_is_still_python_s():
    places = (9,) * 300
    values = tuple(random.Random(3).uniform(-1e6, 1e6) for _ in places)
    assert decimals.row_formatter(places)(values) == python_row(values, places)
