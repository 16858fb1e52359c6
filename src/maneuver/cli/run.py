"""`maneuver run FILE`: check, run into a folder, the reports, the summary (docs/results.md)."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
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
                              args.calibration, lab=lab_of(args), params=dict(args.set))
    except ManeuverError as e:
        print_errors(e, err)
        return EXIT_BAD
    if plan is None:
        err.file.write(f"error: {args.file} holds procedures only: it runs in a sequence that uses it\n")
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
    from maneuver.inbox import CONTROL_FILE, Inbox

    inbox = Inbox(out_dir / CONTROL_FILE)  # `maneuver ctl`, and the live display's keys
    observer, live = _display(args, plan, out, pacer, inbox) if show else (None, None)
    options = RunOptions(noise=not args.no_noise, pacer=pacer, publish_every_s=0.25 if pacer else 1.0, inbox=inbox)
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


def _display(args, plan, out, pacer, inbox):
    """-> (observer, live): the live display on a terminal, its keys when the keyboard is one too
    (docs/console.md); plain lines otherwise."""
    if not out.is_terminal or args.no_tui:
        from maneuver.tui import PlainLines

        return PlainLines(out).observe, None
    from rich.live import Live

    from maneuver.inbox import Command
    from maneuver.tui import Dashboard, Keyboard, Keys

    keys = None
    if sys.stdin.isatty():  # a run without a terminal ignores the keyboard
        keys = Keys(lambda name, reason, value: inbox.put(Command(name, reason, value, "key")))
    dashboard = Dashboard(plan.sequence.name or str(args.file), plan.bench.name, pacer, keys)
    live = Live(dashboard, console=out, refresh_per_second=4)
    return dashboard.observe, (_both(live, Keyboard(keys, sys.stdin.fileno())) if keys else live)


@contextmanager
def _both(live, keyboard):
    with live, keyboard:
        yield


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
