"""A study's parameter sets: the grid of its `vary` lines times the draws of its `sample` lines.

Each `vary` multiplies the runs by its number of values; the `sample` lines of a study draw the
same number n of values, each from its own seeded generator (numpy PCG64), so a study's runs are
the same on every machine. Every grid point gets the same n draws (common random numbers), so the
grid points differ only by the grid's parameters. docs/regression.md.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from maneuver.model import sequence as m
from maneuver.params import overrides

if TYPE_CHECKING:  # numpy is imported where a study draws its samples: checking a sequence needs none
    import numpy as np


MAX_RUNS = 100_000  # a study's parameter sets, each a run


@dataclass(frozen=True, slots=True)
class ParameterSet:
    index: int  # 0-based, grid-major
    values: tuple[tuple[str, float], ...]  # (table.key, value), in the order the study declares them
    sample: int | None  # the draw, 0-based, when the study samples

    def as_dict(self) -> dict[str, float]:
        return dict(self.values)

    @property
    def label(self) -> str:
        return " ".join(f"{overrides.short_name(k)}={v:.6g}" for k, v in self.values)


class VariationError(ValueError):
    def __init__(self, span: m.Span, message: str, hint: str | None = None):
        super().__init__(message)
        self.span, self.message, self.hint = span, message, hint


def _draws(s: m.Sample) -> np.ndarray:
    import numpy as np

    rng = np.random.Generator(np.random.PCG64(s.seed))
    if s.distribution == "normal":
        return rng.normal(s.a, s.b, s.n)
    return rng.uniform(s.a, s.b, s.n)


def resolve(key: str, params: frozenset[str] | None) -> str:
    """A varied key as a study keeps it: a vehicle parameter's `table.key`, or the name of one of
    the sequence's parameters (`params`; None: any name that is no vehicle parameter's, for a
    regress matrix, whose sequences' parameters are checked with each sequence)."""
    if params is not None and key in params:
        return key
    try:
        return overrides.resolve(key)
    except overrides.OverrideError:
        if params is None and "." not in key:
            return key
        raise


def expand(variations: tuple[m.Vary | m.Sample, ...], params: frozenset[str] | None = frozenset()) -> list[ParameterSet]:
    """Every parameter set of a study; one empty set when there is nothing to vary. `params`: the
    sequence's own parameters, which a study may vary too (a key without a dot in the sets)."""
    _check_keys(variations, params)
    grid = [v for v in variations if isinstance(v, m.Vary)]
    samples = [v for v in variations if isinstance(v, m.Sample)]
    _check_size(variations, grid, samples)
    grid_keys = [resolve(v.key, params) for v in grid]
    sample_keys = [resolve(s.key, params) for s in samples]
    draws = [_draws(s) for s in samples]
    n = samples[0].n if samples else None
    out = []
    for point in itertools.product(*(v.values for v in grid)):
        for k in range(n or 1):
            values = tuple(zip(grid_keys, point)) + tuple((key, float(d[k])) for key, d in zip(sample_keys, draws))
            out.append(ParameterSet(len(out), values, k if n else None))
    return out


def _check_keys(variations: tuple[m.Vary | m.Sample, ...], params: frozenset[str] | None) -> None:
    """Every varied parameter exists, and is varied once."""
    keys: dict[str, m.Span] = {}
    for v in variations:
        try:
            key = resolve(v.key, params)
        except overrides.OverrideError as e:
            raise VariationError(v.span, e.message, e.hint) from None
        if key in keys:
            raise VariationError(v.span, f"'{v.key}' is varied twice (line {keys[key].line} varies it too)")
        keys[key] = v.span


def _check_size(variations: tuple[m.Vary | m.Sample, ...], grid: list[m.Vary], samples: list[m.Sample]) -> None:
    """The samples are drawn together (one n), and the study is not too big to run."""
    if len({s.n for s in samples}) > 1:
        raise VariationError(samples[1].span, f"the samples of a study are drawn together: n {samples[1].n} here, "
                                              f"n {samples[0].n} on line {samples[0].span.line}",
                             "give every sample line the same n")
    runs = math.prod(len(v.values) for v in grid) * (samples[0].n if samples else 1)
    if runs > MAX_RUNS:
        raise VariationError(variations[0].span, f"a study of {runs} runs: at most {MAX_RUNS} can run",
                             "vary fewer values or draw fewer samples")


def spans(variations: tuple[m.Vary | m.Sample, ...], params: frozenset[str] = frozenset()) -> dict[str, m.Span]:
    """Where each varied parameter (table.key) is declared, for errors about its values."""
    return {resolve(v.key, params): v.span for v in variations}
