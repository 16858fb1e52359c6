"""Variant prediction (the VW coastdown study's experiment; docs/physics.md VAR-1..2).

The reference car (manual) and the variant (automatic) are coasted down on a bench set for the
reference. The difference of their bench coefficients, after absorbing f1 into f0 over the
coastdown's range, is the variant's own contribution as the bench sees it (the transmission, and
whatever else differs on the rollers); added to the reference's road coefficients it predicts the
variant's road load. That is compared, speed by speed, with the variant's road truth: its physics
(mass, drag area, rolling and drive-line losses, sim/physical_load.py) where its file describes
them, which the bench sees only in part; the error is the method's, an outcome of the experiment.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from maneuver.procedures.corrections import absorb_f1
from maneuver.sim.physical_load import reference_road_load
from maneuver.sim.roadload import KMH_PER_MPS, Coefficients

if TYPE_CHECKING:
    from maneuver.params.vehicle import Vehicle


def road_truth(vehicle: Vehicle) -> tuple[Callable[[float], float], str]:
    """-> (F(v), v in km/h, and where it comes from): the variant's road load from its physics at NBR
    10312's reference conditions where the file has a [physical] table ("physics"), else its
    [road_load] table ("road_load", an assumption of the file: then the check compares two files)."""
    if vehicle.physical is not None:
        road = reference_road_load(vehicle)
        return (lambda v_kmh: road(v_kmh / KMH_PER_MPS)), "physics"
    return vehicle.road_load.coefficients().force_at_kmh, "road_load"


def bench_difference(reference_bench: Coefficients, variant_bench: Coefficients,
                     v_low_kmh: float, v_high_kmh: float) -> Coefficients:
    """VAR-1: the variant's contribution, the difference of the two cars' bench fits in NBR 10312's
    two-term form (COR-3, f1 absorbed over the coastdown's range)."""
    return absorb_f1(variant_bench, v_low_kmh, v_high_kmh) - absorb_f1(reference_bench, v_low_kmh, v_high_kmh)


def two_term_fit(force_at_kmh: Callable[[float], float], v_low_kmh: float, v_high_kmh: float) -> Coefficients:
    """VAR-2: f0 + f2 v^2 by least squares over [v_low, v_high] (1 km/h apart), as a road coastdown in
    NBR 10312's form would give it for a car with this road load (COR-4 for a quadratic one)."""
    v = np.linspace(v_low_kmh, v_high_kmh, int(round(v_high_kmh - v_low_kmh)) + 1)
    f = np.array([force_at_kmh(x) for x in v])
    (f0, f2), *_ = np.linalg.lstsq(np.stack([np.ones_like(v), v * v], axis=1), f, rcond=None)
    return Coefficients(float(f0), 0.0, float(f2))


def predict(reference_bench: Coefficients, variant_bench: Coefficients, reference_road: Coefficients,
            truth_at_kmh: Callable[[float], float], v_low_kmh: float, v_high_kmh: float,
            speeds_kmh: list[float]) -> dict:
    """-> the contribution, the prediction, the truth (in two-term form too) and the difference at each
    speed, 100 (predicted - truth) / truth."""
    delta = bench_difference(reference_bench, variant_bench, v_low_kmh, v_high_kmh)
    predicted = absorb_f1(reference_road, v_low_kmh, v_high_kmh) + delta
    truth = two_term_fit(truth_at_kmh, v_low_kmh, v_high_kmh)
    rows = []
    for v in speeds_kmh:
        fp, ft = predicted.force_at_kmh(v), truth_at_kmh(v)
        rows.append({"speed_kmh": v, "predicted_N": round(fp, 6), "truth_N": round(ft, 6),
                     "difference_pct": round((fp - ft) / ft * 100.0, 6)})
    return {
        "contribution": {"f0_N": round(delta.f0_N, 6), "f2_N_per_kmh2": round(delta.f2_N_per_kmh2, 8)},
        "predicted": {"f0_N": round(predicted.f0_N, 6), "f2_N_per_kmh2": round(predicted.f2_N_per_kmh2, 8)},
        "truth": {"f0_N": round(truth.f0_N, 6), "f2_N_per_kmh2": round(truth.f2_N_per_kmh2, 8)},
        "coefficient_difference_pct": {
            "f0": round((predicted.f0_N - truth.f0_N) / truth.f0_N * 100.0, 6),
            "f2": round((predicted.f2_N_per_kmh2 - truth.f2_N_per_kmh2) / truth.f2_N_per_kmh2 * 100.0, 6)
            if truth.f2_N_per_kmh2 else None},
        "speeds": rows,
    }
