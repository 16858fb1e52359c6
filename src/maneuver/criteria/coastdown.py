"""Criteria on what a step's coastdowns measured: the band-time rule and the fitted coefficients.

Every coastdown is judged on its own against the original target (roller-bench thesis section 3.2.5), and a
step with several coastdowns also reports the mean and standard deviation of band times and fit.
"""

from __future__ import annotations

from maneuver.analysis import coastdown as cd
from maneuver.criteria.base import Judgement
from maneuver.criteria.compare import not_evaluated
from maneuver.model import sequence as m
from maneuver.params.vehicle import Vehicle
from maneuver.record.measurements import CoastdownRecord
from maneuver.record.results import CriterionResult
from maneuver.procedures.corrections import K0_GTR15_PER_K, REFERENCES, absorb_f1, to_reference, two_term_equivalent
from maneuver.procedures.statistics import monte_carlo, precision_pct, student_t
from maneuver.sim.roadload import KMH_PER_MPS, Coefficients

_UNITS = {"f0": ("f0_N", "N"), "f1": ("f1_N_per_kmh", "N/(km/h)"), "f2": ("f2_N_per_kmh2", "N/(km/h)^2")}


def rule_of(step: m.Step) -> cd.ToleranceRule:
    checks = [c for c in step.checks if isinstance(c, m.BandTimeCheck)]
    if not checks:
        return cd.DEFAULT_RULE
    clauses = []
    for c in checks:
        op = c.band_range.op if c.band_range else None
        speed = c.band_range.speed.value if c.band_range else 0.0
        where = f" {op} {c.band_range.speed.text}" if c.band_range else ""
        clauses.append((op, speed, c.tolerance.value, f"band_time within {c.tolerance.text}{where}"))
    return cd.ToleranceRule(tuple(clauses))


def evaluate(rec: CoastdownRecord, target: Coefficients, mass_kg: float):
    """-> (target band times, fit or None) of a coastdown, computed once and kept on the record: the
    step's figures after each coastdown and the step's judgement at its end read the same."""
    if rec.evaluation is None:
        tt = cd.target_band_times(target, mass_kg, rec.edges)
        measured = [(e, t) for e, t in zip(rec.edges, rec.band_times_s) if t is not None]
        fit = cd.fit_coefficients([e for e, _ in measured], [t for _, t in measured], mass_kg,
                                  rec.fit_terms) if len(measured) >= len(rec.fit_terms) else None
        rec.evaluation = (tt, fit)
    return rec.evaluation


def correction_of(step: m.Step):
    """The step's `correct to reference` line as (reference, k0), or None."""
    c = next((x for x in step.checks if isinstance(x, m.CorrectToReference)), None)
    if c is None:
        return None
    return REFERENCES[c.reference], (c.k0_per_K if c.k0_per_K is not None else K0_GTR15_PER_K)


def judge_coastdowns(step: m.Step, records: list[CoastdownRecord], vehicle: Vehicle | None, seed: int = 0):
    """-> (criteria, per-coastdown tables for result.json, statistics over the step's coastdowns)."""
    if not records or vehicle is None:
        return [], [], None
    rule = rule_of(step)
    correction = correction_of(step)
    mass = vehicle.effective_mass_kg
    target = vehicle.road_load.coefficients()
    criteria: list[CriterionResult] = []
    tables: list[dict] = []
    fits: list[cd.Fit] = []
    corrected_fits: list[Coefficients] = []
    for rec in records:
        tt, fit = evaluate(rec, target, mass)
        bands = cd.judge_bands(rec.edges, rec.band_times_s, tt, rule)
        corrected = None
        if fit is not None and correction is not None:
            corrected = to_reference(fit.coefficients, rec.temperature_K, rec.pressure_Pa, *correction)
        if fit is not None and not rec.superseded:
            fits.append(fit)
            if corrected is not None:
                corrected_fits.append(corrected)
        tables.append(_table(rec, bands, fit, corrected, correction))
        if rec.superseded:  # a road-load setting pass: reported, judged by its `repeat until` only
            continue
        criteria += _band_criteria(step, rec, bands, rule)
        criteria += [_coefficient_criterion(step, rec, c, fit, corrected, correction, target)
                     for c in step.checks if isinstance(c, m.CoefCheck)]
    current = [r for r in records if not r.superseded]
    return criteria, tables, _statistics(current, fits, corrected_fits, mass, seed)


def _band_criteria(step: m.Step, rec: CoastdownRecord, bands, rule: cd.ToleranceRule) -> list[CriterionResult]:
    """One criterion per clause of the band rule (roller-bench thesis's 5 % / 10 %) for one coastdown."""
    tag = f"coastdown {rec.index}"
    out = []
    for op, speed, tol, label in rule.clauses:
        covered = [b for b in bands if b.rule == label]
        if not covered:
            continue
        judged = [b for b in covered if b.error_pct is not None]
        worst = max(judged, key=lambda b: abs(b.error_pct), default=None)
        failing = [b for b in covered if b.verdict in ("failed", "missing")]
        if failing:
            parts = [f"{b.v_high_kmh:.0f}-{b.v_low_kmh:.0f} km/h: " +
                     (f"{b.error_pct:+.2f} %" if b.error_pct is not None else "not measured")
                     for b in failing]
            message = f"{tag}: {len(failing)} band(s) outside +-{tol * 100:g} %: " + ", ".join(parts)
        else:
            message = f"{tag}: every band within +-{tol * 100:g} % (worst {worst.error_pct:+.2f} % in " \
                      f"{worst.v_high_kmh:.0f}-{worst.v_low_kmh:.0f} km/h)" if worst else f"{tag}: no band"
        out.append(CriterionResult(
            name=f"check {label} ({tag})", kind="band_time", expected=f"|error| <= {tol * 100:g} %",
            expected_value=tol * 100.0, actual=abs(worst.error_pct) if worst else None, unit="%",
            time_s=rec.end_s, verdict="failed" if failing else "passed", message=message, step=step.name,
            details=tuple(b.as_dict() for b in failing) if failing else (),
        ))
    return out


def _coefficient_criterion(step: m.Step, rec: CoastdownRecord, c: m.CoefCheck, fit, corrected, correction,
                           target: Coefficients) -> CriterionResult:
    """`check f0 within 5 % of target` for one coastdown: its fit (corrected, if the step corrects)."""
    tag = f"coastdown {rec.index}"
    name = f"check {c.coef} within {c.tolerance.text} of target ({tag})"
    key, unit = _UNITS[c.coef]
    if fit is None:
        return CriterionResult(name=name, kind="coefficient", expected="", expected_value=None, actual=None,
                               unit=unit, time_s=rec.end_s, verdict="failed",
                               message=f"{tag}: too few bands were measured to fit {c.coef}", step=step.name)
    against, note = target, ""
    if "f1" not in fit.terms and target.f1_N_per_kmh != 0.0:
        # a two-term fit is judged against the target in the same form, over this
        # coastdown's speed range (COR-4), not against the three-term f0
        lo, hi = speed_range_kmh(rec.edges)
        against = two_term_equivalent(target, lo, hi)
        note = f" (its f0-f2 form over {lo:g}-{hi:g} km/h)"
    want = getattr(against, key)
    got = getattr(corrected if corrected is not None else fit.coefficients, key)
    err = abs(got - want) / abs(want) if want != 0 else abs(got)
    ok = err <= c.tolerance.value + 1e-12
    return CriterionResult(
        name=name, kind="coefficient", expected=f"{want:.6g} {unit} +- {c.tolerance.text}", expected_value=want,
        actual=got, unit=unit, time_s=rec.end_s, verdict="passed" if ok else "failed",
        message=f"{tag}: fitted {c.coef}{' corrected to ' + correction[0].name if correction else ''} = "
                f"{got:.6g} {unit}, target {want:.6g} {unit}{note} "
                f"({(got - want) / want * 100 if want else 0:+.2f} %)",
        step=step.name)


def _table(rec: CoastdownRecord, bands, fit, corrected, correction) -> dict:
    return {
        "index": rec.index,
        "statement": rec.label,
        "start_s": round(rec.start_s, 6),
        "end_s": round(rec.end_s, 6),
        "complete": rec.complete,
        "superseded": rec.superseded,
        "bands": [b.as_dict() for b in bands],
        "fit": _fit_dict(fit, rec),
        "ambient": {"temperature_degC": round(rec.temperature_K - 273.15, 6),
                    "pressure_kPa": round(rec.pressure_Pa / 1000.0, 6)},
        **({"fit_corrected": {"reference": correction[0].name, "k0_per_K": correction[1],
                              **corrected.as_dict(6)}} if corrected is not None else {}),
    }


def speed_range_kmh(edges: list[tuple[float, float]]) -> tuple[float, float]:
    return min(lo for _, lo in edges) * KMH_PER_MPS, max(hi for hi, _ in edges) * KMH_PER_MPS


def _fit_dict(fit: cd.Fit | None, rec: CoastdownRecord) -> dict | None:
    if fit is None:
        return None
    out = fit.coefficients.as_dict(6)
    out["terms"] = list(fit.terms)
    out["rms_band_time_residual_pct"] = round(fit.rms_residual_pct, 6)
    if "f1" in fit.terms:  # VW coastdown study's two-term form, f1 absorbed over the coastdown's range (COR-3)
        eq = absorb_f1(fit.coefficients, *speed_range_kmh(rec.edges))
        out["f0_f2_equivalent"] = {"f0_N": round(eq.f0_N, 6), "f2_N_per_kmh2": round(eq.f2_N_per_kmh2, 6)}
    return out


MONTE_CARLO_SAMPLES = 10000


def _statistics(records: list[CoastdownRecord], fits: list[cd.Fit], corrected: list[Coefficients],
                mass_kg: float, seed: int) -> dict | None:
    if len(records) < 2:
        return None
    n_bands = min(len(r.edges) for r in records)
    bands = []
    means, stds = [], []
    for j in range(n_bands):
        times = [r.band_times_s[j] for r in records if r.band_times_s[j] is not None]
        mean, std = cd.mean_std(times)
        means.append(mean)
        stds.append(std)
        hi, lo = records[0].edges[j]
        p = precision_pct(times)
        bands.append({"v_high_kmh": round(hi * KMH_PER_MPS, 6), "v_low_kmh": round(lo * KMH_PER_MPS, 6),
                      "n": len(times), "mean_s": _r(mean), "stdev_s": _r(std),
                      "precision_pct": None if p is None else round(p, 6)})
    out = {"coastdowns": len(records), "band_times": bands, "fit": _mean_std_of([f.coefficients for f in fits])}
    precisions = [b["precision_pct"] for b in bands]
    out["precision_pct"] = None if any(p is None for p in precisions) or not precisions else max(precisions)
    out["student_t"] = student_t(len(records))
    if corrected:
        out["fit_corrected"] = _mean_std_of(corrected)
    complete = all(t is not None for r in records for t in r.band_times_s[:n_bands])
    if len(records) >= 3 and complete and fits:
        out["monte_carlo"] = monte_carlo(records[0].edges[:n_bands], means, stds, mass_kg, fits[0].terms,
                                         MONTE_CARLO_SAMPLES, seed)
    return out


def _mean_std_of(coefs: list[Coefficients]) -> dict:
    out = {}
    for key in ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2"):
        vals = [getattr(c, key) for c in coefs]
        mean, std = cd.mean_std(vals)
        out[key] = {"n": len(vals), "mean": _r(mean), "stdev": _r(std)}
    return out


def _r(x: float) -> float | None:
    return None if x != x else round(x, 6)


def judge(step: m.Step, measured, ctx) -> Judgement:
    """The band-time rule and the fitted coefficients of every coastdown, and their statistics; a
    coastdown the step's early end cut short is reported, and its checks are not evaluated."""
    records = measured.coastdowns
    criteria, tables, stats = judge_coastdowns(step, records, ctx.vehicle, ctx.seed)
    if measured.cut_short and records and not records[-1].complete and ctx.vehicle is not None:
        criteria, _, stats = judge_coastdowns(step, records[:-1], ctx.vehicle, ctx.seed)
        tag = f"coastdown {records[-1].index}"
        criteria = criteria + [not_evaluated(f"check {label} ({tag})", "band_time", "%", step.name, measured.cut_short, tag)
                               for *_, label in rule_of(step).clauses]
        criteria += [not_evaluated(f"check {c.coef} within {c.tolerance.text} of target ({tag})", "coefficient",
                                   _UNITS[c.coef][1], step.name, measured.cut_short, tag)
                     for c in step.checks if isinstance(c, m.CoefCheck)]
    return Judgement(criteria, {"coastdowns": tables, "statistics": stats})
