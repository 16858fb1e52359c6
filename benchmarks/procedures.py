"""The figures of docs/procedures.md: how well each bench procedure does on the virtual bench.

    python benchmarks/procedures.py

Every run has the load-cell noise on and the default seed. The hidden truths (the rig's parasitic
loss, the cars' own losses on the rollers) are read here only to score the procedures.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np

from maneuver.plan import check_sequence
from maneuver.procedures.statistics import precision_pct
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
from maneuver.sim.roadload import Coefficients

ROOT = Path(__file__).resolve().parent.parent
SEQ = ROOT / "sequences"


def run(path: Path, out: Path | None = None):
    plan = check_sequence(path)
    return plan, run_plan(plan, out, RunOptions(noise=True))


def worst_N(c: dict, truth: Coefficients) -> float:
    fit = Coefficients(c["f0_N"], c["f1_N_per_kmh"], c["f2_N_per_kmh2"])
    return max(abs(fit.force_at_kmh(v) - truth.force_at_kmh(v)) for v in np.arange(15.0, 130.01, 0.5))


def calibration(tmp: Path) -> None:
    print("## Calibration (unloaded rollers), hidden loss 26 N + 0.07 v + 0.0013 v^2, bench file says 0")
    text = (ROOT / "src/maneuver/benches/single_roller_2wd.toml").read_text()
    text = re.sub(r"^\[parasitic_loss\].*", "[parasitic_loss]\nf0_N = 26.0\nf1_N_per_kmh = 0.07\n"
                  "f2_N_per_kmh2 = 0.0013\n\n[calibration]\nf0_N = 0.0\nf2_N_per_kmh2 = 0.0\n", text, flags=re.S | re.M)
    (tmp / "bench.toml").write_text(text)
    seq = (SEQ / "calibrate_bench.mnv").read_text().replace("bench single_roller_2wd", 'bench "bench.toml"')
    (tmp / "cal.mnv").write_text(seq)
    _, res = run(tmp / "cal.mnv")
    truth = Coefficients(26.0, 0.07, 0.0013)
    print("| mode | f0 N | f1 N/(km/h) | f2 N/(km/h)^2 | worst error 15..130 km/h, N | simulated s |")
    print("|---|---|---|---|---|---|")
    for s in res.steps:
        c = s.procedures["calibration"]
        print(f"| {s.name} | {c['f0_N']:.3f} | {c['f1_N_per_kmh']:.5f} | {c['f2_N_per_kmh2']:.6f} | "
              f"{worst_N(c, truth):.3f} | {s.end_s - s.start_s:.0f} |")


def setting() -> None:
    print("\n## Road-load setting, bench set to the target at first (the car's losses unknown)")
    print("| sequence | pass | dyno set f0 / f1 / f2 | worst band % | force error N | met |")
    print("|---|---|---|---|---|---|")
    for name in ("road_load_setting", "road_load_setting_van"):
        plan, res = run(SEQ / f"{name}.mnv")
        for it in res.steps[0].procedures["iterations"]:
            d = it["dyno_set"]
            print(f"| {name} | {it['pass']} | {d['f0_N']:.2f} / {d['f1_N_per_kmh']:.4f} / {d['f2_N_per_kmh2']:.5f} | "
                  f"{it['band_error_pct']:.3f} | {it['force_error_N']:.2f} | {it['met']} |")
        truth = plan.vehicle.road_load.coefficients() - plan.vehicle.on_rollers.coefficients()
        d = res.dyno_set
        print(f"| {name}: target - hidden car losses | | {truth.f0_N:.2f} / {truth.f1_N_per_kmh:.4f} / "
              f"{truth.f2_N_per_kmh2:.5f} | | | verification: {res.steps[1].verdict} |")


def force_vs_speed() -> None:
    print("\n## Force control (RLS) and speed control (XiL), the same coastdown of the sedan")
    _, res = run(SEQ / "rls_vs_xil.mnv")
    print("| step | worst band error % | f0 N | f1 N/(km/h) | f2 N/(km/h)^2 |")
    print("|---|---|---|---|---|")
    for s in res.steps:
        c = s.coastdowns[0]
        worst = max(abs(b["error_pct"]) for b in c["bands"])
        f = c["fit"]
        print(f"| {s.name} | {worst:.3f} | {f['f0_N']:.2f} | {f['f1_N_per_kmh']:.4f} | {f['f2_N_per_kmh2']:.5f} |")


def corrections() -> None:
    print("\n## Correction to reference (GTR 15 form), sequences/reference_conditions.mnv")
    _, res = run(SEQ / "reference_conditions.mnv")
    ref = res.steps[0].coastdowns[0]["fit"]
    hot = res.steps[1].coastdowns[0]

    def f(c, v):
        return c["f0_N"] + c["f1_N_per_kmh"] * v + c["f2_N_per_kmh2"] * v * v

    print("| speed km/h | at 20 degC, 100 kPa, N | at 30 degC, 95 kPa, N | corrected, N | corrected vs reference % |")
    print("|---|---|---|---|---|")
    for v in (20, 50, 80, 120):
        a, b, c = f(ref, v), f(hot["fit"], v), f(hot["fit_corrected"], v)
        print(f"| {v} | {a:.2f} | {b:.2f} | {c:.2f} | {(c - a) / a * 100:+.3f} |")


def precision() -> None:
    print("\n## Precision stop rule, sequences/precision_stop.mnv: `repeat until precision <= 0.025 % at most 10`")
    _, res = run(SEQ / "precision_stop.mnv")
    its = res.steps[0].procedures["iterations"]
    print("| n | precision % | met |")
    print("|---|---|---|")
    for it in its:
        p = "-" if it["precision_pct"] is None else f"{it['precision_pct']:.4f}"
        print(f"| {it['coastdown']} | {p} | {it['met']} |")


def monte_carlo() -> None:
    print("\n## Monte Carlo over the ten coastdowns of sequences/nbr10312.mnv (compact MT)")
    _, res = run(SEQ / "nbr10312.mnv")
    st = res.steps[1].statistics
    print("| coefficient | mean of fits | stdev of fits | Monte Carlo mean | MC stdev | MC 2.5 % | MC 97.5 % |")
    print("|---|---|---|---|---|---|---|")
    for k in ("f0_N", "f2_N_per_kmh2"):
        mc = st["monte_carlo"][k]
        print(f"| {k} | {st['fit'][k]['mean']:.6g} | {st['fit'][k]['stdev']:.3g} | {mc['mean']:.6g} | "
              f"{mc['stdev']:.3g} | {mc['p2_5']:.6g} | {mc['p97_5']:.6g} |")
    print(f"precision over the ten: {st['precision_pct']:.4f} % (t = {st['student_t']})")


def variant(tmp: Path) -> None:
    print("\n## Variant prediction, sequences/variant_prediction.mnv")
    plan, res = run(SEQ / "variant_prediction.mnv", tmp / "var")
    p = res.steps[-1].procedures["prediction"]
    print(f"contribution f0 {p['contribution']['f0_N']:+.2f} N, f2 {p['contribution']['f2_N_per_kmh2']:+.5f}; "
          f"predicted f0 {p['predicted']['f0_N']:.2f} N, f2 {p['predicted']['f2_N_per_kmh2']:.5f}; "
          f"truth ({p['truth_from']}, two-term over 30..100 km/h) f0 {p['truth']['f0_N']:.2f} N, "
          f"f2 {p['truth']['f2_N_per_kmh2']:.5f}; predicted - truth: f0 {p['coefficient_difference_pct']['f0']:+.2f} %, "
          f"f2 {p['coefficient_difference_pct']['f2']:+.2f} % (the VW coastdown study: +6.8 %, +2 %)")
    parts = variant_error_parts(plan)
    print("| speed km/h | predicted N | truth N | difference % | the study's % | air N | tyres N | "
          "two-term form N | bench N |")
    print("|---|---|---|---|---|---|---|---|---|")
    study = {30.0: "+5.7", 100.0: "+3.2"}
    for r in p["speeds"]:
        v = r["speed_kmh"]
        air, tyres, form = (f(v) for f in parts)
        bench = r["predicted_N"] - r["truth_N"] - air - tyres - form
        print(f"| {v:g} | {r['predicted_N']:.1f} | {r['truth_N']:.1f} | {r['difference_pct']:+.2f} | "
              f"{study.get(v, '')} | {air:+.2f} | {tyres:+.2f} | {form:+.2f} | {bench:+.2f} |")


def variant_error_parts(plan):
    """Where the prediction's error comes from, from the two cars' physics (PHY-2, 3, 5; the hidden
    truths read only to score): the automatic's extra air drag, which the rollers never carry; its
    tyres, all four on the road against the front ones on the drum; the two-term form, which puts
    the automatic's drive-line f1 into f0 over 30..100 km/h. What is left is the bench's own (the
    automatic's heavier driven axle on the manual's inertia setting, the load cell's noise)."""
    from maneuver.sim.environment import Environment
    from maneuver.sim.physical_load import PhysicalRoadLoad

    mt, at = plan.vehicle, plan.cars["../vehicles/compact_1l0_at.toml"]
    r = plan.bench.roller.radius_m
    pm, pa = PhysicalRoadLoad(mt, Environment(), r), PhysicalRoadLoad(at, Environment(), r)
    rho = Environment().rho()

    def air(v):
        return -0.5 * rho * (at.physical.cd * at.physical.frontal_area_m2 - mt.physical.cd * mt.physical.frontal_area_m2) \
            * (v / 3.6) ** 2

    def roll(load, v, drum):  # the tyres' part of the road (all four) or of the drum (the driven axle)
        return (load.car_on_rollers_estimate(v / 3.6) - load.drive_line_N(v / 3.6)) if drum else \
            (load.road_force(v / 3.6) - load.drive_line_N(v / 3.6)
             - 0.5 * rho * load.ph.cd * load.ph.frontal_area_m2 * (v / 3.6) ** 2)

    def tyres(v):
        return (roll(pa, v, True) - roll(pm, v, True)) - (roll(pa, v, False) - roll(pm, v, False))

    def form(v):
        slope = at.physical.drive_line_drag_N_per_kmh - mt.physical.drive_line_drag_N_per_kmh
        return slope * (65.0 - v)

    return air, tyres, form


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        calibration(tmp)
        setting()
        force_vs_speed()
        corrections()
        precision()
        monte_carlo()
        variant(tmp)


if __name__ == "__main__":
    main()
