"""Command line: ``maneuver check FILE...``, ``maneuver run FILE`` and ``maneuver dyno-sim``.

Exit codes: 0 every check passed, 1 a check failed, 2 bad input or an aborted run.
No traceback reaches a user for bad input: every ManeuverError is rendered as path:line:col.
"""

from __future__ import annotations

import argparse
import glob
from dataclasses import replace
import os
import signal
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table
from rich.text import Text

from maneuver import __version__
from maneuver.errors import ManeuverError, SequenceSemanticError, SourceError, SourceErrors
from maneuver.units import UNITS

EXIT_OK, EXIT_FAILED, EXIT_BAD = 0, 1, 2


def _parse_duration(text: str) -> float:
    """'1ms', '10 ms', '0.001 s' -> seconds."""
    t = text.replace(" ", "")
    for unit in ("ms", "min", "s", "h"):
        if t.endswith(unit):
            try:
                return UNITS[unit].to_si(float(t[: -len(unit)]))
            except ValueError:
                break
    raise argparse.ArgumentTypeError(f"not a duration: '{text}' (write e.g. 1ms or 0.01s)")


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"not a number of workers: '{text}' (1 or more)")
    return n


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="maneuver", description="Test sequences for chassis dynamometers.")
    p.add_argument("--version", action="version", version=f"maneuver {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    c = sub.add_parser("check", help="parse and validate sequences without running them")
    c.add_argument("files", nargs="+", type=Path)
    c.add_argument("--vehicle", type=Path, help="vehicle file instead of the one the sequence names")
    c.add_argument("--bench", help="bench name or file instead of the one the sequence names")
    c.add_argument("--calibration", type=Path, help="a saved parasitic-loss calibration to check against the bench")

    r = sub.add_parser("run", help="check, then run a sequence on its bench")
    r.add_argument("file", type=Path)
    r.add_argument("--vehicle", type=Path, help="vehicle file instead of the one the sequence names")
    r.add_argument("--bench", help="bench name or file instead of the one the sequence names")
    r.add_argument("--out", type=Path, help="output folder (default: runs/<sequence file name without .mnv>)")
    r.add_argument("--step", type=_parse_duration, help="control step, e.g. 1ms (default 10 ms)")
    r.add_argument("--physics-step", type=_parse_duration,
                   help="integration step of the virtual plant, dividing the control step (default: the same)")
    r.add_argument("--calibration", type=Path,
                   help="a saved parasitic-loss calibration (calibration.toml of a calibration run)")
    r.add_argument("--seed", type=int, help="seed of the load-cell noise")
    r.add_argument("--no-noise", action="store_true", help="switch the virtual load cell's noise off")
    r.add_argument("--quiet", action="store_true", help="no progress display and no result table")
    r.add_argument("--no-tui", action="store_true", help="plain lines instead of the live display on a terminal")
    r.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=None,
                   help="pace every control step to the wall clock (default: on for a CAN bench, off otherwise)")
    r.add_argument("--overrun", choices=("warn", "stop"), default="stop",
                   help="what real-time pacing does when steps overrun their period (default: stop)")
    r.add_argument("--overrun-limit", type=int, default=10, metavar="N",
                   help="with --overrun stop: this many overruns in a row stop the run safely (default 10)")

    r.add_argument("--no-mdf", action="store_true", help="no recording.mf4 beside recording.csv")

    g = sub.add_parser("regress", help="run a batch of sequences against vehicles, in parallel (docs/regression.md)")
    g.add_argument("inputs", nargs="*",
                   help="a regress.toml matrix, or sequence files and globs (default: ./regress.toml)")
    g.add_argument("--vehicles", nargs="+", metavar="FILE", default=[],
                   help="vehicle files and globs to run every sequence against (default: each sequence's own)")
    g.add_argument("--bench", help="bench name or file instead of the one each sequence names")
    g.add_argument("--out", type=Path, help="the batch's folder (default: runs/<matrix or batch name>)")
    g.add_argument("--workers", type=_positive_int,
                   help="local worker processes (default: the matrix's, else the CPU count)")
    g.add_argument("--cluster", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead of locally")
    g.add_argument("--baseline", type=Path, metavar="DIR", help="compare key figures with DIR/baseline.json")
    g.add_argument("--update-baseline", action="store_true",
                   help="write this batch's figures as the baseline (into --baseline DIR, else the batch's folder)")
    g.add_argument("--rerun-failed", type=Path, metavar="DIR", help="run again only what did not pass in batch DIR")
    g.add_argument("--mdf", action="store_true", help="also write each run's recording.mf4")
    g.add_argument("--run-reports", choices=("all", "failed"), default="all",
                   help="each run's report.html for every run, or only for those that did not pass (a large "
                        "study's summary is in index.html either way)")
    g.add_argument("--quiet", action="store_true", help="no line per finished run")
    g.add_argument("--dry-run", action="store_true",
                   help="check every run and list them, with the pairs that do not apply; run nothing")

    rp = sub.add_parser("report", help="write a run folder's reports again (junit.xml, recording.mf4)")
    rp.add_argument("dir", type=Path)
    rp.add_argument("--no-mdf", action="store_true", help="no recording.mf4")

    pl = sub.add_parser("plot", help="PNGs of recorded channels of a run folder")
    pl.add_argument("dir", type=Path)
    pl.add_argument("channels", nargs="*", help="recording.csv columns (default: speed, set speed, force)")
    pl.add_argument("--out", type=Path, help="the PNG file (default: DIR/plot_<channels>.png)")

    d = sub.add_parser("dyno-sim", help="the virtual bench as a dyno peer on a CAN bus (docs/can.md)")
    d.add_argument("--bench", default="can_2wd", help="bench name or file with a [can] table (default can_2wd)")
    d.add_argument("--vehicle", type=Path, help="the car standing on the rollers (default: none)")
    d.add_argument("--step", type=_parse_duration, default=0.01, help="the peer's physics step per command")
    d.add_argument("--seed", type=int, default=0, help="seed of the load-cell noise")
    d.add_argument("--no-noise", action="store_true", help="switch the load cell's noise off")
    d.add_argument("--fault", action="append", default=[], metavar="NAME@SECONDS",
                   help="inject a fault at a time of the peer's clock, e.g. nan_force@5; names: "
                        "silence, stall_alive, fault_bit, nan_force, range_force, garbage, exit")
    d.add_argument("--idle-exit", type=float, metavar="SECONDS",
                   help="end once the host has been silent this long (default: run until stopped)")
    return p


def _print_errors(err: ManeuverError, console: Console) -> None:
    # plain text, never wrapped or styled: editors and CI parse path:line:col
    text = err.render() if isinstance(err, (SourceError, SourceErrors)) else f"error: {err}"
    stream = console.file
    stream.write(text + "\n")
    stream.flush()


def cmd_check(args, err: Console, out: Console) -> int:
    from maneuver.plan import check_sequence

    worst = EXIT_OK
    for f in args.files:
        try:
            check_sequence(f, args.vehicle, args.bench, calibration=args.calibration)
            out.print(f"{f}: ok", markup=False, highlight=False, soft_wrap=True)  # one line per file, however long
        except ManeuverError as e:
            _print_errors(e, err)
            worst = EXIT_BAD
    return worst


def cmd_run(args, err: Console, out: Console) -> int:
    from maneuver.plan import check_sequence
    from maneuver.report.result import EXIT_CODES, write_result
    from maneuver.scheduler.runner import RunOptions, Runner

    try:
        plan = check_sequence(args.file, args.vehicle, args.bench, args.step, args.seed, args.physics_step,
                              args.calibration)
    except ManeuverError as e:
        _print_errors(e, err)
        return EXIT_BAD
    if plan.sequence.variations:
        from maneuver.model.variation import expand

        seq = plan.sequence
        _print_errors(SequenceSemanticError(seq.path, seq.variations[0].span,
                                            f"this sequence is a study of {len(expand(seq.variations))} runs",
                                            f"run it with: maneuver regress {args.file}", source=seq.source), err)
        return EXIT_BAD
    out_dir = args.out or Path("runs") / args.file.stem
    show = not args.quiet
    realtime = args.realtime if args.realtime is not None else plan.bench.kind == "can"
    pacer = None
    if realtime:
        from maneuver.scheduler.clock import RealTimePacer

        pacer = RealTimePacer(plan.timestep_s, args.overrun, args.overrun_limit)
    dashboard = None
    observer = None
    if show and out.is_terminal and not args.no_tui:
        from maneuver.tui import Dashboard

        dashboard = Dashboard(plan.sequence.name or str(args.file), plan.bench.name, pacer)
        observer = dashboard.observe
    elif show:
        from maneuver.tui import PlainLines

        observer = PlainLines(out).observe
    options = RunOptions(out_dir=out_dir, noise=not args.no_noise, observer=observer, pacer=pacer,
                         publish_every_s=0.25 if pacer else 1.0)
    try:
        runner = Runner(plan, options)
    except ManeuverError as e:
        _print_errors(e, err)
        return EXIT_BAD
    wall0 = time.perf_counter()
    if dashboard is not None:
        from rich.live import Live

        with Live(dashboard, console=out, refresh_per_second=4):
            result = runner.run()
    else:
        result = runner.run()
    wall = time.perf_counter() - wall0
    write_result(result, out_dir)
    _reports(out_dir, err, not args.no_mdf)
    if show:
        _print_summary(result, out, out_dir, wall)
    return EXIT_CODES[result.verdict]


_STYLE = {"passed": "green", "failed": "red", "aborted": "bold red", "skipped": "dim", "not evaluated": "yellow",
          "not judged": "dim", "missing": "red"}


def _verdict(v: str) -> Text:
    return Text(v, style=_STYLE.get(v, ""))


def _print_summary(result, out: Console, out_dir: Path, wall_s: float) -> None:
    seq = result.plan.sequence
    car = result.plan.vehicle.name if result.plan.vehicle is not None else "none (unloaded rollers)"
    out.print(f"[bold]{seq.name or seq.path}[/]  vehicle: {car}  bench: {result.plan.bench.name}  "
              f"control: {result.plan.control}")
    t = Table(title="Steps and criteria", show_lines=False)
    for col in ("step", "criterion", "expected", "actual", "verdict"):
        t.add_column(col)
    for s in result.steps:
        t.add_row(Text(s.name, style="bold"), Text(s.message[:80]) if s.verdict != "passed" else "", "",
                  "", _verdict(s.verdict))
        for c in s.criteria:
            actual = "" if c.actual is None else f"{c.actual:.4g} {c.unit}".strip()
            t.add_row("", c.name.removeprefix("check "), c.expected, actual,
                      _verdict(c.verdict))
    out.print(t)
    for s in result.steps:
        shown = s.coastdowns if len(s.coastdowns) <= 3 else s.coastdowns[-1:]  # all of them are in result.json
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
                           _verdict(b['verdict']))
            fit = cdn["fit"]
            if fit:
                bt.caption = (f"fit: f0 {fit['f0_N']:.2f} N, f1 {fit['f1_N_per_kmh']:.4f} N/(km/h), "
                              f"f2 {fit['f2_N_per_kmh2']:.5f} N/(km/h)^2")
            out.print(bt)
        if s.statistics:
            st = s.statistics["fit"]
            out.print(f"{s.name}: over {s.statistics['coastdowns']} coastdowns: "
                      f"f0 {st['f0_N']['mean']:.2f} +- {st['f0_N']['stdev']:.2f} N, "
                      f"f1 {st['f1_N_per_kmh']['mean']:.4f} +- {st['f1_N_per_kmh']['stdev']:.4f} N/(km/h), "
                      f"f2 {st['f2_N_per_kmh2']['mean']:.5f} +- {st['f2_N_per_kmh2']['stdev']:.5f} N/(km/h)^2",
                      markup=False, highlight=False)
        _print_procedures(s, out)
    style = _STYLE.get(result.verdict, "")
    reason = f" ({result.reason})" if result.reason else ""
    factor = result.duration_s / wall_s if wall_s > 0 else float("inf")
    out.print(f"[{style}]verdict: {result.verdict}[/]{reason}  simulated {result.duration_s:.1f} s in "
              f"{wall_s:.2f} s ({factor:.0f}x real time)  ->  {out_dir}/result.json")


def _coefs(c: dict) -> str:
    return (f"f0 {c['f0_N']:.2f} N, f1 {c.get('f1_N_per_kmh', 0.0):.4f} N/(km/h), "
            f"f2 {c['f2_N_per_kmh2']:.5f} N/(km/h)^2")


def _print_procedures(s, out: Console) -> None:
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
                      _num(it["precision_pct"], ".3f"), _verdict("passed" if it["met"] else "failed"))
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


def _reports(out_dir: Path, err: Console, mdf: bool) -> bool:
    """junit.xml and recording.mf4 next to result.json; a failure here loses nothing already written."""
    from maneuver.report.reports import write_reports

    try:
        write_reports(out_dir, mdf)
        return True
    except Exception as e:  # a report is derived: the run's own files are complete whatever happens here
        err.file.write(f"error: cannot write the reports in {out_dir}: {type(e).__name__}: {e}\n")
        return False


def cmd_regress(args, err: Console, out: Console) -> int:
    from maneuver.regress import batch as b
    from maneuver.regress.matrix import Matrix, RunGroup, load_matrix

    tolerances = None
    if args.rerun_failed is not None:
        if args.inputs or args.vehicles:
            err.file.write("error: --rerun-failed DIR takes the runs from DIR/batch.json; give no inputs\n")
            return EXIT_BAD
        plan, earlier = b.rerun_plan(args.rerun_failed)
        name, tolerances, workers = earlier["name"] + "-rerun", earlier.get("tolerances"), None
        earlier_dir = args.rerun_failed.resolve()
        default_out = earlier_dir.with_name(earlier_dir.name + "-rerun")
    else:
        inputs = args.inputs or (["regress.toml"] if Path("regress.toml").is_file() else [])
        if not inputs:
            err.file.write("error: give a regress.toml matrix or sequence files (no ./regress.toml here)\n")
            return EXIT_BAD
        matrices = [i for i in inputs if i.endswith(".toml")]
        if matrices and (len(inputs) > 1 or args.vehicles):
            err.file.write("error: a matrix names its sequences and vehicles itself: give it alone\n")
            return EXIT_BAD
        if matrices:
            path = Path(matrices[0])
            matrix, text = load_matrix(path)
            base, mpath = path.parent, str(path)
        else:
            single = len(inputs) == 1 and not glob.has_magic(inputs[0])
            matrix = Matrix(name=Path(inputs[0]).stem if single else "batch",
                            runs=[RunGroup(sequences=inputs, vehicles=args.vehicles)])
            base, mpath, text = Path.cwd(), "", ""
        if args.bench:
            matrix = matrix.model_copy(update={"runs": [r.model_copy(update={"bench": args.bench})
                                                        for r in matrix.runs]})
        plan = b.expand(matrix, base, mpath, text)
        name, workers = matrix.name, matrix.workers
        tolerances = {k: t.model_dump() for k, t in matrix.tolerances.items()}
        default_out = Path("runs") / name
    plan.specs[:] = [replace(s, mdf=args.mdf or s.mdf, html=args.run_reports) for s in plan.specs]
    out_dir = args.out or default_out
    if args.rerun_failed is not None and out_dir.resolve() == args.rerun_failed.resolve():
        err.file.write("error: the rerun needs its own --out folder: DIR keeps the batch it reruns\n")
        return EXIT_BAD
    workers = args.workers or workers or os.cpu_count() or 1

    def progress(i: int, n: int, rec: dict) -> None:
        why = f"  {rec['message'].splitlines()[0][:100]}" if rec["message"] and rec["verdict"] != "passed" else ""
        out.print(f"[{i}/{n}] {rec['id']}: ", _verdict(rec["verdict"]), why, sep="", markup=False, soft_wrap=True)

    if args.dry_run:
        return _dry_run(plan, out)
    where = args.cluster or f"{workers} local worker{'s' if workers != 1 else ''}"
    skipped = sum(r["verdict"] == "not applicable" for r in plan.decided.values())
    if not args.quiet:
        out.print(f"{name}: {len(plan.specs)} runs on {where}"
                  + (f"; {skipped} sequence-vehicle pairs not applicable" if skipped else ""), markup=False)
    wall0 = time.perf_counter()
    result = b.run_batch(plan, b.BatchOptions(out=out_dir, name=name, workers=workers, cluster=args.cluster,
                                              baseline=args.baseline, update_baseline=args.update_baseline,
                                              tolerances=tolerances, progress=None if args.quiet else progress))
    wall = time.perf_counter() - wall0
    summary = (out_dir / "summary.txt").read_text(encoding="utf-8")
    if not args.quiet:
        out.print(summary.rstrip(), markup=False, highlight=False, soft_wrap=True)
    out.print("verdict: ", _verdict(result["verdict"]), f"  {len(plan.specs)} runs in {wall:.1f} s  ->  "
              f"{out_dir}/index.html", sep="", soft_wrap=True, markup=False, highlight=False)
    return b.exit_code(result)


def _dry_run(plan, out: Console) -> int:
    """The batch's runs as they would go, each checked with its parameters; nothing runs."""
    from maneuver.plan import check_sequence

    worst = EXIT_OK
    specs = {s.id: s for s in plan.specs}
    for rid in plan.order:
        if rid in plan.decided:
            rec = plan.decided[rid]
            worst = EXIT_BAD if rec["verdict"] == "error" else worst
            out.print(f"{rid}: ", _verdict(rec["verdict"]), f"  {rec['message'].splitlines()[0]}", sep="",
                      soft_wrap=True, markup=False, highlight=False)
            continue
        s = specs[rid]
        try:
            check_sequence(s.sequence, s.vehicle, s.bench, s.step_s, s.seed, s.physics_step_s,
                           variation=dict(s.variation) or None)
            out.print(f"{rid}: ok", markup=False, highlight=False, soft_wrap=True)
        except ManeuverError as e:
            worst = EXIT_BAD
            out.print(f"{rid}: ", _verdict("error"), sep="", soft_wrap=True, markup=False)
            _print_errors(e, out)
    out.print(f"{len(plan.specs)} runs, {len(plan.decided)} decided without running", markup=False)
    return worst


def cmd_report(args, err: Console, out: Console) -> int:
    if not (args.dir / "result.json").is_file():
        err.file.write(f"error: {args.dir} holds no result.json: not a run's output folder\n")
        return EXIT_BAD
    if not _reports(args.dir, err, not args.no_mdf):
        return EXIT_BAD
    out.print(f"{args.dir}: junit.xml" + ("" if args.no_mdf else ", recording.mf4"), markup=False, highlight=False,
              soft_wrap=True)
    return EXIT_OK


def cmd_plot(args, err: Console, out: Console) -> int:
    from maneuver.report.plot import PlotError, plot_channels

    if not (args.dir / "recording.csv").is_file():
        err.file.write(f"error: {args.dir} holds no recording.csv: not a run's output folder\n")
        return EXIT_BAD
    try:
        path = plot_channels(args.dir, args.channels, args.out)
    except PlotError as e:
        err.file.write(f"error: {e}\n")
        return EXIT_BAD
    out.print(str(path), markup=False, highlight=False, soft_wrap=True)
    return EXIT_OK


def cmd_dyno_sim(args, err: Console, out: Console) -> int:
    from maneuver.bench import can_protocol as cp
    from maneuver.bench.dyno_sim import FAULTS, DynoPeer
    from maneuver.params.bench import load_bench, resolve_bench
    from maneuver.params.vehicle import load_vehicle

    faults = {}
    for f in args.fault:
        name, _, at = f.partition("@")
        if name not in FAULTS:
            err.file.write(f"error: unknown fault '{name}'; faults: {', '.join(FAULTS)}\n")
            return EXIT_BAD
        try:
            faults[name] = float(at or 0.0)
        except ValueError:
            err.file.write(f"error: '{f}': the time after @ is in seconds, e.g. {name}@5\n")
            return EXIT_BAD
    params = load_bench(resolve_bench(args.bench, Path.cwd()))
    vehicle = load_vehicle(args.vehicle) if args.vehicle else None
    problem = None
    if params.can is None:
        problem = f"the bench '{params.name}' has no [can] table"
    elif not 1e-4 <= args.step <= 0.1:
        problem = f"--step must lie between 0.1 ms and 100 ms, got {args.step * 1e3:g} ms"
    elif args.idle_exit is not None and args.idle_exit <= 0.0:
        problem = "--idle-exit takes a time in seconds above zero"
    elif params.layout != "2wd_single_axle" and (vehicle is None or vehicle.physical is None):
        problem = f"a {params.layout} bench carries a car with a [physical] table: give --vehicle FILE"
    elif params.layout == "2wd_single_axle" and vehicle is not None and vehicle.physical is not None \
            and vehicle.physical.driven_axle == "both":
        problem = f"the vehicle '{vehicle.name}' drives both axles: it needs a 4x2 or a 4x4 bench"
    if problem:
        err.file.write(f"error: {problem}\n")
        return EXIT_BAD
    try:
        bus = cp.open_bus(params.can)
    except Exception as e:  # python-can raises many kinds for a missing interface or device
        err.file.write(f"error: cannot open the CAN bus ({params.can.interface}, {params.can.channel}): {e}\n")
        return EXIT_BAD
    out.print(f"dyno peer '{params.name}' on {params.can.interface} {params.can.channel}"
              f"{', car ' + vehicle.name if vehicle else ', rollers unloaded'}", markup=False, highlight=False)
    try:
        DynoPeer(params, vehicle, bus, args.step, args.seed, not args.no_noise, faults).serve(
            idle_exit_s=args.idle_exit)
    finally:
        bus.shutdown()
    return EXIT_OK


def _on_signal(signum, frame) -> None:
    """SIGINT and SIGTERM take the run's controlled stop; further signals wait for it to end."""
    from maneuver.errors import Interrupted

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    name = signal.Signals(signum).name
    reason = f"interrupted by {name}" + (" (Ctrl-C)" if signum == signal.SIGINT else "")
    from maneuver.regress.worker import request_stop

    request_stop(reason)  # a batch running in this process starts no run after this one
    raise Interrupted(reason)


def _warn_stale_hot_loop(err: Console) -> None:
    """In a checkout, an edit to a compiled module's source does nothing until it is built again."""
    from maneuver import hot_loop

    for src in hot_loop.stale():
        err.file.write(f"warning: {src} changed after it was compiled; the old build runs until "
                       f"`pip install -e .` builds it again\n")


def main(argv: list[str] | None = None) -> int:
    no_color = bool(os.environ.get("NO_COLOR"))
    out = Console(no_color=no_color, highlight=False)
    err = Console(stderr=True, no_color=no_color, highlight=False)
    args = _parser().parse_args(argv)
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    if args.command in ("run", "regress"):
        _warn_stale_hot_loop(err)
    try:
        if args.command == "check":
            return cmd_check(args, err, out)
        if args.command == "dyno-sim":
            return cmd_dyno_sim(args, err, out)
        if args.command == "report":
            return cmd_report(args, err, out)
        if args.command == "plot":
            return cmd_plot(args, err, out)
        if args.command == "regress":
            return cmd_regress(args, err, out)
        return cmd_run(args, err, out)
    except ManeuverError as e:
        _print_errors(e, err)
        return EXIT_BAD
    except KeyboardInterrupt as e:
        err.file.write(f"{getattr(e, 'reason', 'interrupted')}\n")
        return EXIT_BAD
    except Exception as e:  # a bug: a message, never a traceback
        files = "; the run's result.json, recording and event log are complete" if args.command == "run" else ""
        err.file.write(f"internal error: {type(e).__name__}: {e}\nthis is a bug in maneuver{files}\n")
        return EXIT_BAD


if __name__ == "__main__":
    sys.exit(main())
