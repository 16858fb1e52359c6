"""The smaller commands: check, report, plot, history, dyno-sim."""

from __future__ import annotations

from pathlib import Path

from maneuver.cli.console import print_errors
from maneuver.errors import ManeuverError, SourceErrors
from maneuver.record.verdicts import EXIT_BAD, EXIT_OK


def cmd_check(args, err, out) -> int:
    from maneuver.cli.parser import lab_of
    from maneuver.plan import check_sequence

    worst = EXIT_OK
    lab = lab_of(args)
    for f in args.files:
        try:
            check_sequence(f, args.vehicle, args.bench, calibration=args.calibration, lab=lab, params=dict(args.set))
            out.print(f"{f}: ok", markup=False, highlight=False, soft_wrap=True)  # one line per file, however long
        except ManeuverError as e:
            print_errors(e, err)
            n = len(e.errors) if isinstance(e, SourceErrors) else 1
            err.file.write(f"{f}: {n} error{'s' if n != 1 else ''}\n")
            worst = EXIT_BAD
    return worst


def cmd_report(args, err, out) -> int:
    from maneuver.report.reports import REPORTS

    if not (args.dir / "result.json").is_file():
        err.file.write(f"error: {args.dir} holds no result.json: not a run's output folder\n")
        return EXIT_BAD
    from maneuver.cli.run import reports

    if not reports(args.dir, err, REPORTS if not args.no_mdf else tuple(r for r in REPORTS if r != "recording.mf4")):
        return EXIT_BAD
    out.print(f"{args.dir}: report.html, junit.xml" + ("" if args.no_mdf else ", recording.mf4"), markup=False, highlight=False,
              soft_wrap=True)
    return EXIT_OK


def cmd_plot(args, err, out) -> int:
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


def cmd_history(args, err, out) -> int:
    from maneuver.history.cli import main as history_main

    return history_main(args, out, err)


def _peer_problem(args, params, vehicle) -> str | None:
    """What makes the peer's options or its bench and car impossible, or None."""
    if params.can is None:
        return f"the bench '{params.name}' has no [can] table"
    if not 1e-4 <= args.step <= 0.1:
        return f"--step must lie between 0.1 ms and 100 ms, got {args.step * 1e3:g} ms"
    if args.idle_exit is not None and args.idle_exit <= 0.0:
        return "--idle-exit takes a time in seconds above zero"
    if params.layout != "2wd_single_axle" and (vehicle is None or vehicle.physical is None):
        return f"a {params.layout} bench carries a car with a [physical] table: give --vehicle FILE"
    if params.layout == "2wd_single_axle" and vehicle is not None and vehicle.physical is not None \
            and vehicle.physical.driven_axle == "both":
        return f"the vehicle '{vehicle.name}' drives both axles: it needs a 4x2 or a 4x4 bench"
    return None


def _free_running_problem(args) -> str | None:
    if args.free_running is None:
        return None
    if not 10.0 <= args.free_running <= 10000.0:
        return f"--free-running takes a rate between 10 and 10000 Hz, got {args.free_running:g}"
    if not 0.01 <= args.time_scale <= 100.0:
        return f"--time-scale lies between 0.01 and 100, got {args.time_scale:g}"
    if not 0.0 <= args.jitter < 0.5:
        return f"--jitter is a fraction in [0, 0.5), got {args.jitter:g}"
    return None


def cmd_dyno_sim(args, err, out) -> int:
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
    problem = _peer_problem(args, params, vehicle) or _free_running_problem(args)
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
    if args.free_running:
        from maneuver.bench.dyno_sim import FreeRunningPeer

        peer = FreeRunningPeer(params, vehicle, bus, args.free_running, args.seed, not args.no_noise, faults,
                               args.time_scale, args.jitter)
    else:
        peer = DynoPeer(params, vehicle, bus, args.step, args.seed, not args.no_noise, faults)
    try:
        peer.serve(idle_exit_s=args.idle_exit)
    finally:
        bus.shutdown()
    if args.free_running:
        out.print(peer.clock_report(), markup=False, highlight=False)
    return EXIT_OK
