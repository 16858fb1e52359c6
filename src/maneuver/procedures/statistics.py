"""Statistics over repeated coastdowns (docs/physics.md ST-1..ST-3).

- The statistical precision of 70/220/EEC: p = t s / sqrt(n) * 100 / T_mean, per band, with the
  directive's Student t for n runs (3.2, 2.8, 2.6, 2.5, 2.4, 2.3 for n = 4..9; 2.2 from 10). Below
  four runs the directive gives no t, so the precision is undefined and a stop rule cannot hold.
- A Monte Carlo estimate of the spread of the fitted coefficients (VW coastdown study): band times drawn from
  normal distributions with the measured means and standard deviations, each draw fitted.
"""

from __future__ import annotations

import math

import numpy as np

from maneuver.analysis.coastdown import fit_coefficients
from maneuver.sim.roadload import KMH_PER_MPS

_T_70_220 = {4: 3.2, 5: 2.8, 6: 2.6, 7: 2.5, 8: 2.4, 9: 2.3}
MIN_RUNS = 4


def student_t(n: int) -> float | None:
    """70/220/EEC's Student t for n runs; None below four runs."""
    if n < MIN_RUNS:
        return None
    return _T_70_220.get(n, 2.2)


def precision_pct(times_s: list[float]) -> float | None:
    """ST-1 for one band: t s / sqrt(n) * 100 / mean."""
    n = len(times_s)
    t = student_t(n)
    if t is None:
        return None
    arr = np.asarray(times_s, dtype=float)
    return float(t * arr.std(ddof=1) / math.sqrt(n) * 100.0 / arr.mean())


def monte_carlo(edges: list[tuple[float, float]], means_s: list[float], stdevs_s: list[float], mass_kg: float,
                terms: tuple[str, ...], samples: int, seed: int) -> dict:
    """ST-2, ST-3: the spread of F0 (F1) F2 over `samples` draws of the band times.

    Each draw is fitted by the regression of the band forces F_j = m dv_j / t_j on the band mid speed
    (vectorised over all draws); the regression's small mid-band bias is taken out by shifting every
    draw by the difference between the exact fit (CD-3) and the regression on the mean band times.
    """
    rng = np.random.Generator(np.random.PCG64(seed))
    hi = np.array([e[0] for e in edges])
    lo = np.array([e[1] for e in edges])
    t = rng.normal(np.asarray(means_s), np.asarray(stdevs_s), size=(samples, len(edges)))
    t = np.maximum(t, 1e-6)
    force = mass_kg * (hi - lo)[None, :] / t
    v = 0.5 * (hi + lo) * KMH_PER_MPS
    cols = [np.ones_like(v), v, v * v] if "f1" in terms else [np.ones_like(v), v * v]
    basis = np.stack(cols, axis=1)
    x, *_ = np.linalg.lstsq(basis, force.T, rcond=None)  # one column of coefficients per draw
    nominal, *_ = np.linalg.lstsq(basis, mass_kg * (hi - lo) / np.asarray(means_s), rcond=None)
    exact = fit_coefficients(edges, list(means_s), mass_kg, terms).coefficients
    names = ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2") if "f1" in terms else ("f0_N", "f2_N_per_kmh2")
    x = x + (np.array([getattr(exact, n) for n in names]) - nominal)[:, None]
    out: dict = {"samples": samples, "seed": seed}
    for name, row in zip(names, x):
        out[name] = {"mean": round(float(row.mean()), 6), "stdev": round(float(row.std(ddof=1)), 6),
                     "p2_5": round(float(np.percentile(row, 2.5)), 6),
                     "p97_5": round(float(np.percentile(row, 97.5)), 6)}
    return out
