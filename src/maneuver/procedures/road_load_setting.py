"""Road-load setting (dyno derivation): the IPEK XiL paper section 2.4, roller-bench thesis section 3.2.5, GTR 15 style.
docs/physics.md RLS-2, RLS-3.

The bench is set with coefficients (A_s, B_s, C_s); a coastdown with the car on the rollers is fitted
(A_m, B_m, C_m); the setting is corrected by target minus measured, A_s <- A_s - (A_m - A_t), and
the coastdown repeated, always judged against the original target. Convergence is either the band
time rule, or GTR 15's force criterion: at each reference speed (the bands' mid speeds) the force
the coastdown measured, m dv / dt over the band, within 10 N of the target's over the same band.
"""

from __future__ import annotations

from maneuver.sim.roadload import KMH_PER_MPS, Coefficients


def adjusted(set_c: Coefficients, measured: Coefficients, target: Coefficients) -> Coefficients:
    """RLS-2: the next set coefficients."""
    return set_c - (measured - target)


def band_forces(edges: list[tuple[float, float]], measured_s: list[float | None], target_s: list[float],
                mass_kg: float) -> list[dict]:
    """RLS-3: per band, the mean force measured and the target's over the same band (both m dv / dt)."""
    out = []
    for (hi, lo), tm, tt in zip(edges, measured_s, target_s):
        f_t = mass_kg * (hi - lo) / tt
        f_m = mass_kg * (hi - lo) / tm if tm else None
        out.append({"speed_kmh": round(0.5 * (hi + lo) * KMH_PER_MPS, 6),
                    "measured_N": None if f_m is None else round(f_m, 6), "target_N": round(f_t, 6),
                    "error_N": None if f_m is None else round(f_m - f_t, 6)})
    return out


def force_error_N(forces: list[dict]) -> float:
    """The largest |measured - target| over the reference speeds; infinite if a band is missing."""
    errs = [abs(f["error_N"]) if f["error_N"] is not None else float("inf") for f in forces]
    return max(errs) if errs else float("inf")
