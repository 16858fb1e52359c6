"""Criteria on what a step's coastdowns measured: the band-time rule and the fitted coefficients.

Every coastdown is judged on its own against the original target (seed 001 section 3.2.5), and a
step with several coastdowns also reports the mean and standard deviation of band times and fit.
"""

from __future__ import annotations

from maneuver.analysis import coastdown as cd
from maneuver.criteria.signal_check import CriterionResult
from maneuver.model import sequence as m
from maneuver.params.vehicle import Vehicle
from maneuver.scheduler.actions import CoastdownRecord
from maneuver.sim.roadload import KMH_PER_MPS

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


def judge_coastdowns(step: m.Step, records: list[CoastdownRecord], vehicle: Vehicle):
    """-> (criteria, per-coastdown tables for result.json, statistics over the step's coastdowns)."""
    if not records:
        return [], [], None
    rule = rule_of(step)
    mass = vehicle.effective_mass_kg
    target = vehicle.road_load.coefficients()
    criteria: list[CriterionResult] = []
    tables: list[dict] = []
    fits: list[cd.Fit] = []
    for rec in records:
        tt = cd.target_band_times(target, mass, rec.edges)
        bands = cd.judge_bands(rec.edges, rec.band_times_s, tt, rule)
        fit = None
        measured = [(e, t) for e, t in zip(rec.edges, rec.band_times_s) if t is not None]
        if len(measured) >= len(rec.fit_terms):
            fit = cd.fit_coefficients([e for e, _ in measured], [t for _, t in measured], mass, rec.fit_terms)
            fits.append(fit)
        tag = f"coastdown {rec.index}"
        for op, speed, tol, label in rule.clauses:
            covered = [b for b in bands if b.rule == label]
            if not covered:
                continue
            judged = [b for b in covered if b.error_pct is not None]
            worst = max(judged, key=lambda b: abs(b.error_pct), default=None)
            failing = [b for b in covered if b.verdict in ("failed", "missing")]
            verdict = "failed" if failing else "passed"
            if failing:
                parts = [f"{b.v_high_kmh:.0f}-{b.v_low_kmh:.0f} km/h: " +
                         (f"{b.error_pct:+.2f} %" if b.error_pct is not None else "not measured")
                         for b in failing]
                message = f"{tag}: {len(failing)} band(s) outside +-{tol * 100:g} %: " + ", ".join(parts)
            else:
                message = f"{tag}: every band within +-{tol * 100:g} % (worst {worst.error_pct:+.2f} % in " \
                          f"{worst.v_high_kmh:.0f}-{worst.v_low_kmh:.0f} km/h)" if worst else f"{tag}: no band"
            criteria.append(CriterionResult(
                name=f"check {label}", kind="band_time", expected=f"|error| <= {tol * 100:g} %",
                expected_value=tol * 100.0, actual=abs(worst.error_pct) if worst else None, unit="%",
                time_s=rec.end_s, verdict=verdict, message=message, step=step.name,
                details=tuple(b.as_dict() for b in failing) if failing else (),
            ))
        for c in step.checks:
            if isinstance(c, m.CoefCheck) and fit is None:
                criteria.append(CriterionResult(
                    name=f"check {c.coef} within {c.tolerance.text} of target", kind="coefficient", expected="",
                    expected_value=None, actual=None, unit=_UNITS[c.coef][1], time_s=rec.end_s,
                    verdict="failed", message=f"{tag}: too few bands were measured to fit {c.coef}", step=step.name))
            if isinstance(c, m.CoefCheck) and fit is not None:
                key, unit = _UNITS[c.coef]
                want = getattr(target, key)
                got = getattr(fit.coefficients, key)
                err = abs(got - want) / abs(want) if want != 0 else abs(got)
                ok = err <= c.tolerance.value + 1e-12
                criteria.append(CriterionResult(
                    name=f"check {c.coef} within {c.tolerance.text} of target", kind="coefficient",
                    expected=f"{want:.6g} {unit} +- {c.tolerance.text}", expected_value=want, actual=got,
                    unit=unit, time_s=rec.end_s, verdict="passed" if ok else "failed",
                    message=f"{tag}: fitted {c.coef} = {got:.6g} {unit}, target {want:.6g} {unit} "
                            f"({(got - want) / want * 100 if want else 0:+.2f} %)",
                    step=step.name))
        tables.append({
            "index": rec.index,
            "statement": rec.label,
            "start_s": round(rec.start_s, 6),
            "end_s": round(rec.end_s, 6),
            "complete": rec.complete,
            "bands": [b.as_dict() for b in bands],
            "fit": _fit_dict(fit),
        })
    return criteria, tables, _statistics(records, fits)


def _fit_dict(fit: cd.Fit | None) -> dict | None:
    if fit is None:
        return None
    out = {k: round(v, 6) for k, v in fit.coefficients.as_dict().items()}
    out["terms"] = list(fit.terms)
    out["rms_band_time_residual_pct"] = round(fit.rms_residual_pct, 6)
    return out


def _statistics(records: list[CoastdownRecord], fits: list[cd.Fit]) -> dict | None:
    if len(records) < 2:
        return None
    n_bands = min(len(r.edges) for r in records)
    bands = []
    for j in range(n_bands):
        times = [r.band_times_s[j] for r in records if r.band_times_s[j] is not None]
        mean, std = cd.mean_std(times)
        hi, lo = records[0].edges[j]
        bands.append({"v_high_kmh": round(hi * KMH_PER_MPS, 6), "v_low_kmh": round(lo * KMH_PER_MPS, 6),
                      "n": len(times), "mean_s": _r(mean), "stdev_s": _r(std)})
    coef = {}
    for key in ("f0_N", "f1_N_per_kmh", "f2_N_per_kmh2"):
        vals = [getattr(f.coefficients, key) for f in fits]
        mean, std = cd.mean_std(vals)
        coef[key] = {"n": len(vals), "mean": _r(mean), "stdev": _r(std)}
    return {"coastdowns": len(records), "band_times": bands, "fit": coef}


def _r(x: float) -> float | None:
    return None if x != x else round(x, 6)
