"""The tyre law's arithmetic on plain numbers (docs/physics.md TY-1, WH-4), for the per-wheel road
model's hot loop: compiled with friction.pxd's C types, interpreted otherwise with the same bytes.
`sim/tyre.py`'s Surface and `sim/wheels.py` call these; the coefficients are a Surface's c1..c5."""

from __future__ import annotations

import math

V_MIN_SLIP = 1.0  # m/s: slip is taken against at least this speed, so it stays finite when moving off
SLOPE_EPS = 1e-4  # the slip step of WH-4's central difference


def mu(c1: float, c2: float, c3: float, c4: float, c5: float, slip: float, v: float, fz_N: float) -> float:
    """TY-1: mu(s) = (c1 (1 - exp(-c2 s)) - c3 s) exp(-c4 s v) (1 - c5 Fz^2), odd in s."""
    s = abs(slip)
    base = c1 * (1.0 - math.exp(-c2 * s)) - c3 * s
    kn = fz_N / 1000.0
    return math.copysign(base * math.exp(-c4 * s * v) * (1.0 - c5 * kn * kn), slip)


def force_and_slope(c1: float, c2: float, c3: float, c4: float, c5: float, s: float, v: float,
                    fz: float) -> tuple[float, float]:
    """WH-4: F = mu(s) Fz, and dF/d(w r) by a central difference in s."""
    f = mu(c1, c2, c3, c4, c5, s, v, fz) * fz
    eps = SLOPE_EPS
    v_min = V_MIN_SLIP
    df_ds = (mu(c1, c2, c3, c4, c5, s + eps, v, fz) - mu(c1, c2, c3, c4, c5, s - eps, v, fz)) / (2 * eps) * fz
    return f, df_ds / max(abs(v), v_min)
