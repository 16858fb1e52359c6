"""The table a run prints at its end: steps, criteria, coastdowns, procedures, the verdict."""

from __future__ import annotations

from pathlib import Path

from rich.markup import escape
from rich.table import Table
from rich.text import Text

from maneuver.cli.console import _STYLE, verdict_text
from maneuver.errors import printable


def print_summary(result, out, out_dir: Path, wall_s: float) -> None:
    seq = result.plan.sequence
    car = result.plan.vehicle.name if result.plan.vehicle is not None else "none (unloaded rollers)"
    # names come from files a sequence names: no markup of theirs, no control characters (errors.printable)
    name, car, bench = (escape(printable(str(x))) for x in (seq.name or seq.path, car, result.plan.bench.name))
    out.print(f"[bold]{name}[/]  vehicle: {car}  bench: {bench}  control: {result.plan.control}")
    t = Table(title="Steps and criteria", show_lines=False)
    for col in ("step", "criterion", "expected", "actual", "verdict"):
        t.add_column(col)
    for s in result.steps:
        t.add_row(Text(s.name, style="bold"), Text(s.message) if s.verdict != "passed" else "", "",
                  "", verdict_text(s.verdict))
        for c in s.criteria:
            actual = "" if c.actual is None else f"{c.actual:.4g} {c.unit}".strip()
            t.add_row("", c.name.removeprefix("check "), c.expected, actual,
                      verdict_text(c.verdict))
    out.print(t)
    for s in result.steps:
        _print_coastdowns(s, out)
        _print_statistics(s, out)
        _print_procedures(s, out)
    if result.operator:  # a touched run says so (docs/console.md)
        n = len(result.operator)
        out.print(f"touched by the operator: {n} command{'s' if n != 1 else ''} "
                  f"({', '.join(o['command'] for o in result.operator[:8])}{' ...' if n > 8 else ''})",
                  markup=False, highlight=False)
    style = _STYLE.get(result.verdict, "")
    reason = f" ({result.reason})" if result.reason else ""
    factor = result.duration_s / wall_s if wall_s > 0 else float("inf")
    out.print(f"[{style}]verdict: {result.verdict}[/]{reason}  simulated {result.duration_s:.1f} s in "
              f"{wall_s:.2f} s ({factor:.0f}x real time)  ->  {out_dir}/result.json")


def _coefs(c: dict) -> str:
    return (f"f0 {c['f0_N']:.2f} N, f1 {c.get('f1_N_per_kmh', 0.0):.4f} N/(km/h), "
            f"f2 {c['f2_N_per_kmh2']:.5f} N/(km/h)^2")


def _print_procedures(s, out) -> None:
    """Calibrations, road-load setting passes and predictions of a step."""
    proc = s.procedures
    if "calibration" in proc:
        c = proc["calibration"]
        out.print(f"{s.name}: calibrated loss F_p(v): {_coefs(c)} ({c['description']}; rms residual "
                  f"{c['rms_residual_N']:.3f} N)", markup=False, highlight=False)
    if "iterations" in proc:
        t = Table(title=f"{s.name}: repeat until")
        for col in ("pass", "coastdown", "dyno set", "band error %", "force error N", "precision %", "met"):
            t.add_column(col, justify="right")
        for it in proc["iterations"]:
            d = it["dyno_set"]
            t.add_row(str(it["pass"]), str(it["coastdown"]),
                      f"{d['f0_N']:.1f} / {d['f1_N_per_kmh']:.3f} / {d['f2_N_per_kmh2']:.5f}",
                      _num(it["band_error_pct"], ".2f"), _num(it["force_error_N"], ".1f"),
                      _num(it["precision_pct"], ".3f"), verdict_text("passed" if it["met"] else "failed"))
        out.print(t)
    if "prediction" in proc:
        p = proc["prediction"]
        t = Table(title=f"{s.name}: predicted road load of {p['variant']}")
        for col in ("speed km/h", "predicted N", "truth N", "difference %"):
            t.add_column(col, justify="right")
        for r in p["speeds"]:
            t.add_row(f"{r['speed_kmh']:g}", f"{r['predicted_N']:.1f}", f"{r['truth_N']:.1f}",
                      f"{r['difference_pct']:+.2f}")
        c = p["contribution"]
        t.caption = f"variant contribution: f0 {c['f0_N']:+.2f} N, f2 {c['f2_N_per_kmh2']:+.5f} N/(km/h)^2"
        out.print(t)


def _num(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _print_coastdowns(s, out) -> None:
    """A step's coastdowns: every band, its times, error and verdict, and the fit (the last one of
    more than three: all of them are in result.json)."""
    shown = s.coastdowns if len(s.coastdowns) <= 3 else s.coastdowns[-1:]
    if len(shown) < len(s.coastdowns):
        out.print(f"{s.name}: {len(s.coastdowns)} coastdowns; the last one:", markup=False, highlight=False)
    for cdn in shown:
        note = " (superseded by a new dyno setting)" if cdn.get("superseded") else ""
        bt = Table(title=f"{s.name}: coastdown {cdn['index']}{note}", show_lines=False)
        for col in ("band km/h", "t target s", "t measured s", "error %", "tol %", "verdict"):
            bt.add_column(col, justify="right")
        for b in cdn["bands"]:
            meas = "-" if b["t_measured_s"] is None else f"{b['t_measured_s']:.3f}"
            errp = "-" if b["error_pct"] is None else f"{b['error_pct']:+.2f}"
            tol = "-" if b["tolerance_pct"] is None else f"{b['tolerance_pct']:g}"
            bt.add_row(f"{b['v_high_kmh']:.0f}-{b['v_low_kmh']:.0f}", f"{b['t_target_s']:.3f}", meas, errp, tol,
                       verdict_text(b['verdict']))
        fit = cdn["fit"]
        if fit:
            bt.caption = (f"fit: f0 {fit['f0_N']:.2f} N, f1 {fit['f1_N_per_kmh']:.4f} N/(km/h), "
                          f"f2 {fit['f2_N_per_kmh2']:.5f} N/(km/h)^2")
        out.print(bt)


def _print_statistics(s, out) -> None:
    if s.statistics:
        st = s.statistics["fit"]
        out.print(f"{s.name}: over {s.statistics['coastdowns']} coastdowns: "
                  f"f0 {st['f0_N']['mean']:.2f} +- {st['f0_N']['stdev']:.2f} N, "
                  f"f1 {st['f1_N_per_kmh']['mean']:.4f} +- {st['f1_N_per_kmh']['stdev']:.4f} N/(km/h), "
                  f"f2 {st['f2_N_per_kmh2']['mean']:.5f} +- {st['f2_N_per_kmh2']['stdev']:.5f} N/(km/h)^2",
                  markup=False, highlight=False)
