"""Coastdown analysis: band times, target band times, tolerance rule, coefficient fit, statistics.

docs/physics.md, eqs. CD-1..CD-4. Speeds are m/s inside, km/h in everything a user reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

from maneuver.sim.roadload import KMH_PER_MPS, Coefficients

if TYPE_CHECKING:  # numpy is imported where it is used: `maneuver check` needs none of it
    import numpy as np


@lru_cache(maxsize=1)
def _gauss_legendre():
    """20-point Gauss-Legendre on each band: exact to rounding for 1/F(v) with F a positive quadratic."""
    import numpy as np

    return np.polynomial.legendre.leggauss(20)


def band_edges(v_start: float, v_end: float, width: float) -> list[tuple[float, float]]:
    """Bands (v_high, v_low) from v_start down to v_end; the last band may be narrower."""
    edges = []
    hi = v_start
    while hi - v_end > 1e-9:
        lo = max(v_end, hi - width)
        edges.append((hi, lo))
        hi = lo
    return edges


def band_time_exact(c: Coefficients, mass_kg: float, v_high: float, v_low: float) -> float:
    """t = integral of m dv / F(v) from v_low to v_high, in closed form (docs/physics.md CD-2)."""
    a, b, q = c.si()
    width = v_high - v_low
    if q == 0.0:
        return mass_kg * (width / a if b == 0.0 else math.log1p(b * width / (a + b * v_low)) / b)
    disc = 4.0 * a * q - b * b
    if disc > 0.0:  # atan(x_hi) - atan(x_lo) as one atan2: no cancellation for a narrow band
        root = math.sqrt(disc)
        x_lo, x_hi = (2.0 * q * v_low + b) / root, (2.0 * q * v_high + b) / root
        return mass_kg * 2.0 / root * math.atan2(2.0 * q * width / root, 1.0 + x_lo * x_hi)
    if disc == 0.0:
        v0 = -b / (2.0 * q)
        return mass_kg / q * (1.0 / (v_low - v0) - 1.0 / (v_high - v0))
    root = math.sqrt(-disc)  # two real roots, the band on one side of both
    v1, v2 = (-b - root) / (2.0 * q), (-b + root) / (2.0 * q)
    return mass_kg / root * math.log(abs((v_high - v2) * (v_low - v1) / ((v_high - v1) * (v_low - v2))))


def target_band_times(c: Coefficients, mass_kg: float, edges: list[tuple[float, float]]) -> list[float]:
    return [band_time_exact(c, mass_kg, hi, lo) for hi, lo in edges]


def _band_times_gl(si: tuple[float, float, float], mass_kg: float, hi: np.ndarray, lo: np.ndarray) -> np.ndarray:
    import numpy as np

    gl_x, gl_w = _gauss_legendre()
    mid = 0.5 * (hi + lo)
    half = 0.5 * (hi - lo)
    v = mid[:, None] + half[:, None] * gl_x[None, :]
    f = si[0] + (si[1] + si[2] * v) * v
    if np.any(f <= 0.0):
        return np.full(len(hi), np.inf)
    return (mass_kg / f * gl_w[None, :]).sum(axis=1) * half


@dataclass(frozen=True, slots=True)
class Fit:
    coefficients: Coefficients
    terms: tuple[str, ...]
    rms_residual_pct: float


def preload() -> None:
    """scipy's least squares imported now: a run does it before its bench opens, since a coastdown's
    end fits with it between two control steps, where an import (a second or more) would trip a CAN
    dyno's watchdog on the host's commands (100 ms)."""
    from scipy import optimize  # noqa: F401


def fit_coefficients(edges: list[tuple[float, float]], times_s: list[float], mass_kg: float,
                     terms: tuple[str, ...] = ("f0", "f1", "f2")) -> Fit:
    """Least-squares fit of F0 (F1) F2 to measured band times.

    Start from the classic regression of F_j = m dv_j / dt_j at the band's mid speed, then refine by
    minimising the relative band-time residuals with the exact band integral, so a run driven by a
    quadratic road load gives back its coefficients without the mid-band bias.
    """
    import numpy as np

    hi = np.array([e[0] for e in edges])
    lo = np.array([e[1] for e in edges])
    t = np.array(times_s, dtype=float)
    use_f1 = "f1" in terms
    v_mid = 0.5 * (hi + lo)
    force = mass_kg * (hi - lo) / t
    cols = [np.ones_like(v_mid), v_mid, v_mid**2] if use_f1 else [np.ones_like(v_mid), v_mid**2]
    x0, *_ = np.linalg.lstsq(np.stack(cols, axis=1), force, rcond=None)

    def to_si(x: np.ndarray) -> tuple[float, float, float]:
        return (x[0], x[1], x[2]) if use_f1 else (x[0], 0.0, x[1])

    def residual(x: np.ndarray) -> np.ndarray:
        model = _band_times_gl(to_si(x), mass_kg, hi, lo)
        return np.where(np.isfinite(model), (model - t) / t, 1e3)

    if len(t) >= len(x0):
        from scipy import optimize

        sol = optimize.least_squares(residual, x0, method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        x = sol.x
    else:
        x = x0
    a0, a1, a2 = to_si(x)
    coeffs = Coefficients(float(a0), float(a1) / KMH_PER_MPS, float(a2) / KMH_PER_MPS**2)
    rms = float(np.sqrt(np.mean(residual(x) ** 2)) * 100.0)
    return Fit(coeffs, terms, rms)


# ---- the tolerance rule ----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class ToleranceRule:
    """Band-time tolerance as a list of (predicate on band mid speed, tolerance, label)."""

    clauses: tuple[tuple[str, float, float, str], ...]  # (op, speed m/s, tolerance ratio, label)

    def tolerance_for(self, v_high: float, v_low: float) -> tuple[float, str] | None:
        mid = 0.5 * (v_high + v_low)
        for op, speed, tol, label in self.clauses:
            if _applies(op, mid, speed):
                return tol, label
        return None


def _applies(op: str | None, mid: float, speed: float) -> bool:
    if op is None:
        return True
    if op == "above":
        return mid > speed
    if op == "at or above":
        return mid >= speed
    if op == "below":
        return mid < speed
    if op == "at or below":
        return mid <= speed
    raise ValueError(op)


DEFAULT_SPLIT_MPS = 55.0 / KMH_PER_MPS
DEFAULT_RULE = ToleranceRule((
    ("above", DEFAULT_SPLIT_MPS, 0.05, "band_time within 5 % above 55 km/h"),
    ("at or below", DEFAULT_SPLIT_MPS, 0.10, "band_time within 10 % at or below 55 km/h"),
))


@dataclass(frozen=True, slots=True)
class Band:
    v_high_kmh: float
    v_low_kmh: float
    t_target_s: float
    t_measured_s: float | None
    error_pct: float | None
    tolerance_pct: float | None
    rule: str | None
    verdict: str  # passed | failed | not judged | missing

    def as_dict(self) -> dict:
        return {
            "v_high_kmh": _r(self.v_high_kmh), "v_low_kmh": _r(self.v_low_kmh),
            "t_target_s": _r(self.t_target_s), "t_measured_s": _r(self.t_measured_s),
            "error_pct": _r(self.error_pct), "tolerance_pct": _r(self.tolerance_pct),
            "rule": self.rule, "verdict": self.verdict,
        }


def _r(x: float | None, digits: int = 6) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return round(float(x), digits)


def judge_bands(edges: list[tuple[float, float]], measured: list[float | None], target: list[float],
                rule: ToleranceRule) -> list[Band]:
    bands = []
    for (hi, lo), tm, tt in zip(edges, measured, target):
        applies = rule.tolerance_for(hi, lo)
        if tm is None:
            bands.append(Band(hi * KMH_PER_MPS, lo * KMH_PER_MPS, tt, None, None,
                              applies[0] * 100 if applies else None, applies[1] if applies else None, "missing"))
            continue
        err = (tm - tt) / tt * 100.0
        if applies is None:
            bands.append(Band(hi * KMH_PER_MPS, lo * KMH_PER_MPS, tt, tm, err, None, None, "not judged"))
            continue
        tol, label = applies
        verdict = "passed" if abs(err) <= tol * 100.0 + 1e-12 else "failed"
        bands.append(Band(hi * KMH_PER_MPS, lo * KMH_PER_MPS, tt, tm, err, tol * 100.0, label, verdict))
    return bands


def mean_std(values: list[float]) -> tuple[float, float]:
    import numpy as np

    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return (math.nan, math.nan)
    std = float(arr.std(ddof=1)) if arr.size > 1 else 0.0
    return float(arr.mean()), std
