"""Variant prediction (seed 002's experiment; docs/physics.md VAR-1).

The reference car (manual) and the variant (automatic) are coasted down on a bench set for the
reference. The difference of their bench coefficients, after absorbing f1 into f0 over the
coastdown's range, is the variant's own contribution (transmission, and what else differs on the
rollers); added to the reference's road coefficients it predicts the variant's road load, which is
compared with the variant's road truth, speed by speed.
"""

from __future__ import annotations

from maneuver.procedures.corrections import absorb_f1
from maneuver.sim.roadload import Coefficients


def predict(reference_bench: Coefficients, variant_bench: Coefficients, reference_road: Coefficients,
            variant_truth: Coefficients, v_low_kmh: float, v_high_kmh: float,
            speeds_kmh: list[float]) -> dict:
    def two(c: Coefficients) -> Coefficients:
        return absorb_f1(c, v_low_kmh, v_high_kmh)

    delta = two(variant_bench) - two(reference_bench)
    predicted = two(reference_road) + delta
    truth = two(variant_truth)
    rows = []
    for v in speeds_kmh:
        fp, ft = predicted.force_at_kmh(v), variant_truth.force_at_kmh(v)
        rows.append({"speed_kmh": v, "predicted_N": round(fp, 6), "truth_N": round(ft, 6),
                     "difference_pct": round((fp - ft) / ft * 100.0, 6)})
    return {
        "contribution": {"f0_N": round(delta.f0_N, 6), "f2_N_per_kmh2": round(delta.f2_N_per_kmh2, 8)},
        "predicted": {"f0_N": round(predicted.f0_N, 6), "f2_N_per_kmh2": round(predicted.f2_N_per_kmh2, 8)},
        "truth": {"f0_N": round(truth.f0_N, 6), "f2_N_per_kmh2": round(truth.f2_N_per_kmh2, 8)},
        "speeds": rows,
    }
