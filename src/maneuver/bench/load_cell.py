"""The virtual bench's load cells (BENCH-3, BENCH-7): seeded noise, resolution, range, and the dual
cell of the roller-bench thesis section 3.2.3.

A dual cell is a 5 kN and a 25 kN cell in series: above a few kN a spring takes the small cell out
of the force path. Switching from one reading to the other would jump (the cells never agree
exactly), so the reading is a blend whose weight is linear in force:

    w = clamp((|F_high| - F_from) / (F_to - F_from), 0, 1),   F = (1 - w) F_low + w F_high

continuous at both ends of the hand-over. Noise is drawn in blocks, so a reading costs a list
index, not a call into numpy.
"""

from __future__ import annotations

import math

import numpy as np

from maneuver.params.bench import LoadCell as LoadCellParams

_BLOCK = 4096


class _Cell:
    def __init__(self, sigma: float, res: float, limit: float, rng: np.random.Generator):
        self.sigma, self.res, self.limit, self.rng = sigma, res, limit, rng
        self.noise = self._draw()
        self.i = 0

    def _draw(self) -> list[float]:
        if self.sigma == 0.0:
            return [0.0] * _BLOCK
        return (self.rng.standard_normal(_BLOCK) * self.sigma).tolist()

    def read(self, f: float) -> float:
        i = self.i
        if i == _BLOCK:
            self.noise = self._draw()
            i = 0
        self.i = i + 1
        x = f + self.noise[i]
        lim = self.limit
        if x > lim:  # a cell beyond its range reads its full scale
            x = lim
        elif x < -lim:
            x = -lim
        res = self.res
        if res <= 0.0:
            return x
        y = x / res
        if y - y != 0.0:  # NaN or infinite: round's own error
            return round(y) * res
        return _round_even(y) * res


def _round_even(y: float) -> float:
    """round(y) for a finite y, as a float: the nearest whole number, a half to the even one (as Python's
    round; in C doubles when compiled, without its integer object). y - floor(y) is exact."""
    f = math.floor(y)
    d = y - f
    if d > 0.5 or (d == 0.5 and f * 0.5 != math.floor(f * 0.5)):
        f += 1.0
    return f + 0.0  # (+0.0: round gives 0, never -0.0)


class LoadCell:
    """``read(force)`` -> what the bench's force measurement reports for that true force."""

    def __init__(self, params: LoadCellParams, rng: np.random.Generator, noise: bool = True):
        k = 1.0 if noise else 0.0
        self.low = _Cell(params.noise_N * k, params.resolution_N, params.range_N, rng)
        hi = params.high
        self.high = None
        if hi is not None:
            self.high = _Cell(hi.noise_N * k, hi.resolution_N, hi.range_N, rng)
            self.f_from = hi.blend_from_N
            self.f_span = hi.blend_to_N - hi.blend_from_N

    def read(self, f: float) -> float:
        high = self.high
        if high is None:
            return self.low.read(f)
        fh = high.read(f)
        fl = self.low.read(f)
        w = (abs(fh) - self.f_from) / self.f_span
        if w <= 0.0:
            return fl
        if w >= 1.0:
            return fh
        return (1.0 - w) * fl + w * fh

    def weight_high(self, f: float) -> float:
        """The 25 kN cell's share of the reading at a force (for reports and tests)."""
        if self.high is None:
            return 0.0
        return min(1.0, max(0.0, (abs(f) - self.f_from) / self.f_span))
