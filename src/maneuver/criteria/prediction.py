"""The variant prediction's check (the VW coastdown study): the road load of a variant predicted from
a reference car's and the bench difference between them (procedures/variant.py), judged over a speed
range against the variant's road truth (its physics, where its file describes it)."""

from __future__ import annotations

from maneuver.criteria.base import Judgement
from maneuver.model import sequence as m
from maneuver.procedures.variant import predict, road_truth
from maneuver.record.results import CriterionResult
from maneuver.sim.roadload import KMH_PER_MPS, Coefficients


def mean_fit(tables: list[dict]) -> Coefficients | None:
    """The mean of a step's fitted coefficients, from its coastdown tables (superseded ones left out)."""
    fits = [t["fit"] for t in tables if t.get("fit") and not t.get("superseded")]
    if not fits:
        return None
    return Coefficients(*(sum(f[k] for f in fits) / len(fits) for k in ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2")))


def judge_prediction(step: m.Step, results: dict, car_of_step: dict):
    """The VW coastdown study's variant prediction from two earlier steps -> (criteria, the prediction table)."""
    pred = next((c for c in step.checks if isinstance(c, m.Predict)), None)
    if pred is None:
        return [], None
    ref, var = results[pred.reference_step], results[pred.variant_step]
    ref_fit, var_fit = mean_fit(ref.coastdowns), mean_fit(var.coastdowns)
    check = next((c for c in step.checks if isinstance(c, m.PredictionCheck)), None)
    if ref_fit is None or var_fit is None:
        crit = [] if check is None else [CriterionResult(
            name="check prediction", kind="prediction", expected="", expected_value=None, actual=None, unit="%",
            time_s=None, verdict="failed", message="a step to predict from has no fitted coastdown",
            step=step.name)]
        return crit, None
    v_lo, v_hi = _first_range(ref.coastdowns)
    lo, hi = (check.v_low.value * KMH_PER_MPS, check.v_high.value * KMH_PER_MPS) if check else (30.0, 100.0)
    speeds = [round(lo + 10.0 * i, 6) for i in range(int((hi - lo) / 10.0 + 1e-9) + 1)]
    if speeds[-1] < hi - 1e-9:
        speeds.append(hi)
    truth, source = road_truth(car_of_step[pred.variant_step])
    table = predict(ref_fit, var_fit, car_of_step[pred.reference_step].road_load.coefficients(), truth,
                    v_lo, v_hi, speeds)
    table["reference_step"], table["variant_step"] = pred.reference_step, pred.variant_step
    table["variant"] = car_of_step[pred.variant_step].name
    table["truth_from"] = source
    if check is None:
        return [], table
    worst = max(table["speeds"], key=lambda r: abs(r["difference_pct"]))
    ok = abs(worst["difference_pct"]) <= check.tolerance.value * 100.0 + 1e-12
    return [CriterionResult(
        name=f"check prediction within {check.tolerance.text} from {check.v_low.text} to {check.v_high.text}",
        kind="prediction", expected=f"|difference| <= {check.tolerance.value * 100:g} %",
        expected_value=check.tolerance.value * 100.0, actual=abs(worst["difference_pct"]), unit="%", time_s=None,
        verdict="passed" if ok else "failed",
        message=f"predicted road load of '{table['variant']}' differs from its road truth by at most "
                f"{abs(worst['difference_pct']):.2f} % (at {worst['speed_kmh']:g} km/h)", step=step.name)], table


def _first_range(tables: list[dict]) -> tuple[float, float]:
    bands = tables[0]["bands"]
    return min(b["v_low_kmh"] for b in bands), max(b["v_high_kmh"] for b in bands)


def judge(step: m.Step, measured, ctx) -> Judgement:
    crit, table = judge_prediction(step, ctx.results, ctx.car_of_step)
    return Judgement(crit, procedures={} if table is None else {"prediction": table})
