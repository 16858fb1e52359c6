"""How well a speed trace was driven: the EPA and WLTP speed windows and the SAE J2951 indices.

Inputs are the driven and the target speed sampled together at 10 Hz (docs/physics.md, TR-1..TR-3,
docs/driver.md for the rules and their sources).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

MPH = 0.44704
STEP_S = 0.1


@dataclass(frozen=True)
class Violation:
    start_s: float
    end_s: float
    side: str  # "high" | "low"
    worst_kmh: float  # furthest outside the window, km/h

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def as_dict(self) -> dict:
        return {"start_s": round(self.start_s, 3), "end_s": round(self.end_s, 3),
                "duration_s": round(self.duration_s, 3), "side": self.side,
                "worst_kmh": round(self.worst_kmh, 4)}


def envelope(target: np.ndarray, half_width_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Max and min of the target within +-half_width_s of each sample (TR-1)."""
    k = int(round(half_width_s / STEP_S))
    padded = np.pad(target, k, mode="edge")
    win = sliding_window_view(padded, 2 * k + 1)
    return win.max(axis=1), win.min(axis=1)


def window_violations(t: np.ndarray, target: np.ndarray, driven: np.ndarray, tol_mps: float, half_width_s: float,
                      min_duration_s: float, excused_low: np.ndarray | None = None) -> list[Violation]:
    """Excursions outside [min(target) - tol, max(target) + tol] over +-half_width_s.

    An excursion counts only if it lasts at least ``min_duration_s`` (EPA: shorter than 2 s is
    allowed); a low excursion with ``excused_low`` true on every sample (full pedal all along: the
    car is at its power limit) is excused (TR-2).
    """
    hi, lo = envelope(target, half_width_s)
    over = driven - (hi + tol_mps)
    under = (lo - tol_mps) - driven
    out: list[Violation] = []
    for side, excess in (("high", over), ("low", under)):
        bad = excess > 1e-9
        if not bad.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate(([0], bad.astype(np.int8), [0]))))
        for s, e in zip(edges[::2], edges[1::2]):
            duration = (e - s) * STEP_S  # n samples at 10 Hz: n x 0.1 s
            if duration + 1e-9 < min_duration_s:
                continue
            if side == "low" and excused_low is not None and excused_low[s:e].all():
                continue  # slow all along at full power: the car is at its limit, not the driver
            out.append(Violation(float(t[s]), float(t[s]) + duration, side, float(excess[s:e].max() * 3.6)))
    out.sort(key=lambda v: v.start_s)
    return out


def epa_window(t, target, driven, full_pedal=None) -> list[Violation]:
    """40 CFR 86.115-78 / 600.109-08: 2 mph above the highest and below the lowest point within
    +-1 s; excursions shorter than 2 s allowed; slow allowed at full power."""
    return window_violations(t, target, driven, 2.0 * MPH, 1.0, 2.0, full_pedal)


def wltp_window(t, target, driven, full_pedal=None) -> list[Violation]:
    """+-2 km/h and +-1 s [U: GTR 15 Annex 6 allows some exceptions, which are not applied here]."""
    return window_violations(t, target, driven, 2.0 / 3.6, 1.0, STEP_S, None)


# ---- SAE J2951 ------------------------------------------------------------------------------------
def _smooth(v: np.ndarray) -> np.ndarray:
    """Centred 5-point moving average; the two samples at each end are set to 0 (as EPA's code)."""
    out = np.zeros_like(v)
    if len(v) >= 5:
        out[2:-2] = sliding_window_view(v, 5).mean(axis=1)
    return out


#: Where a speed counts as standstill after smoothing (m/s), and whose speed decides it: EPA's
#: REVS_SAEJ2951.m zeroes both traces where the *driven* one is at or below it (`Vd(Vd<=0.03)=0;
#: Vt(Vd<=0.03)=0`), the default; "each" zeroes each trace by its own speed (maneuver before issue 20).
STANDSTILL_MPS = 0.03
ZERO_MASKS = ("driven", "each")


def _prepare(target: np.ndarray, driven: np.ndarray, zero_mask: str) -> tuple[np.ndarray, np.ndarray]:
    """TR-3 steps 2-3: smooth both traces twice, then set the standstill samples to 0."""
    vt, vd = _smooth(_smooth(target)), _smooth(_smooth(driven))
    if zero_mask == "driven":
        still = vd <= STANDSTILL_MPS
        vt[still] = 0.0
        vd[still] = 0.0
    elif zero_mask == "each":
        vt[vt <= STANDSTILL_MPS] = 0.0
        vd[vd <= STANDSTILL_MPS] = 0.0
    else:
        raise ValueError(f"unknown J2951 zero mask '{zero_mask}'; known: {', '.join(ZERO_MASKS)}")
    return vt, vd


@dataclass(frozen=True)
class J2951:
    er_pct: float
    dr_pct: float
    eer_pct: float
    ascr_pct: float
    iwr_pct: float
    rmsse_kmh: float
    cycle_energy_target_J: float
    cycle_energy_driven_J: float

    def as_dict(self) -> dict:
        return {k: (round(float(v), 6) if v == v else None) for k, v in self.__dict__.items()}


def _terms(v: np.ndarray, f: tuple[float, float, float], me: float):
    a = np.zeros_like(v)
    a[1:-1] = (v[2:] - v[:-2]) / (2 * STEP_S)
    d = v * STEP_S
    f_rl = np.where(v > 0.0, f[0] + f[1] * v + f[2] * v * v, 0.0)
    f_i = me * a
    ce = float(np.sum(np.maximum(0.0, f_rl + f_i) * d))
    asc = float(STEP_S * np.sum(np.abs(a)))
    iw = float(np.sum(np.where(f_i >= 0.0, f_i * d, 0.0)))
    return ce, float(d.sum()), asc, iw


def _rating(driven: float, target: float) -> float:
    """100 (driven - target) / target; undefined (nan) for a target that never moves."""
    return 100.0 * (driven - target) / target if target > 0.0 else math.nan


def j2951(target: np.ndarray, driven: np.ndarray, roadload_si: tuple[float, float, float],
          test_mass_kg: float, zero_mask: str = "driven") -> J2951:
    """TR-3, as EPA computes it (REVS_SAEJ2951.m): 10 Hz, smoothed twice, both traces zeroed where
    the driven speed stands still, Me = 1.015 ETW. `zero_mask="each"` zeroes each trace by its own
    speed instead (not EPA's; kept to compare with results computed that way)."""
    vt, vd = _prepare(np.asarray(target, float), np.asarray(driven, float), zero_mask)
    me = 1.015 * test_mass_kg
    ce_t, d_t, asc_t, iw_t = _terms(vt, roadload_si, me)
    ce_d, d_d, asc_d, iw_d = _terms(vd, roadload_si, me)
    er = _rating(ce_d, ce_t)
    dr = _rating(d_d, d_t)
    eer = 100.0 * (1.0 - (1.0 + dr / 100.0) / (1.0 + er / 100.0)) if er == er and dr == dr else math.nan
    ascr = _rating(asc_d, asc_t)
    iwr = _rating(iw_d, iw_t)
    rmsse = float(np.sqrt(np.mean((vd - vt) ** 2))) * 3.6
    return J2951(er, dr, eer, ascr, iwr, rmsse, ce_t, ce_d)
