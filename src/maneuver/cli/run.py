"""`maneuver run FILE`: check, run into a folder, the reports, the summary (docs/results.md)."""

from __future__ import annotations

import time
from pathlib import Path

from maneuver import stopping
from maneuver.cli.console import print_errors
from maneuver.errors import ManeuverError, SequenceSemanticError
from maneuver.record.verdicts import EXIT_BAD, EXIT_CODES


def cmd_run(args, err, out) -> int:
    from maneuver.cli.parser import lab_of
    from maneuver.plan import check_sequence
    from maneuver.scheduler.runner import RunOptions
    from maneuver.session import run_plan

    try:
        plan = check_sequence(args.file, args.vehicle, args.bench, args.step, args.seed, args.physics_step,
                              args.calibration, lab=lab_of(args))
    except ManeuverError as e:
        print_errors(e, err)
        return EXIT_BAD
    if plan.sequence.variations:
        from maneuver.plan.variation import expand

        seq = plan.sequence
        print_errors(SequenceSemanticError(seq.path, seq.variations[0].span,
                                            f"this sequence is a study of {len(expand(seq.variations))} runs",
                                            f"run it with: maneuver regress {args.file}", source=seq.source), err)
        return EXIT_BAD
    if args.out is None:  # runs/<file name>: a name such as '...mnv' would lead out of runs/
        from maneuver.regress.names import check_id

        check_id(args.file.stem, f"{args.file}: the default --out runs/<name>")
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
    options = RunOptions(noise=not args.no_noise, pacer=pacer, publish_every_s=0.25 if pacer else 1.0)
    live = None
    if dashboard is not None:
        from rich.live import Live

        live = Live(dashboard, console=out, refresh_per_second=4)
    wall0, started = time.perf_counter(), time.time()
    try:
        result = run_plan(plan, out_dir, options, observer, live=live)
    except ManeuverError as e:
        print_errors(e, err)
        return EXIT_BAD
    wall = time.perf_counter() - wall0
    reports(out_dir, err, ("report.html",) + (("junit.xml",) if args.junit else ())
             + (("recording.mf4",) if args.mdf else ()))
    if show:
        from maneuver.cli.summary import print_summary

        print_summary(result, out, out_dir, wall)
    from maneuver.history.hook import record_run
    record_run(args, out_dir, out, err, started, wall)  # after every file: it never changes the exit code
    return EXIT_CODES[result.verdict]


def reports(out_dir: Path, err, wanted: tuple[str, ...]) -> bool:
    """The reports after result.json, best effort (report/reports.py); -> whether all were written.
    A report that was not is said on stderr; the exit code stays the one result.json implies."""
    from maneuver.report.reports import write_reports

    with stopping.STOP.polled():
        status = write_reports(out_dir, wanted, stopping.STOP)
    for name, what in status.items():
        if what != "written":
            err.file.write(f"warning: {out_dir / name} {what}\n")
    return all(what == "written" for what in status.values())
