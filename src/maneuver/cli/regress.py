"""`maneuver regress`: a batch from a matrix or from files (docs/regression.md)."""

from __future__ import annotations

import glob
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

from maneuver.cli.console import print_errors, verdict_text
from maneuver.errors import ManeuverError
from maneuver.record.verdicts import EXIT_BAD, EXIT_OK


@dataclass
class _Batch:
    """What the command line asks to run: the planned runs and where their batch comes from."""

    plan: object  # regress/batch.py Planned
    name: str
    tolerances: dict | None
    workers: int | None
    default_out: Path
    matrix: object = None  # the matrix (regress/matrix.py), when a matrix or files were given
    matrix_path: str = ""


def _rerun(args) -> _Batch:
    from maneuver.cli.parser import lab_of
    from maneuver.regress import batch as b

    if args.inputs or args.vehicles:
        raise b.BatchError("--rerun-failed DIR takes the runs from DIR/batch.json; give no inputs")
    plan, earlier = b.rerun_plan(args.rerun_failed, lab_of(args))
    earlier_dir = args.rerun_failed.resolve()
    return _Batch(plan, earlier["name"] + "-rerun", earlier.get("tolerances"), None,
                  earlier_dir.with_name(earlier_dir.name + "-rerun"))


def _from_inputs(args) -> _Batch:
    from maneuver.cli.parser import lab_of
    from maneuver.regress import batch as b
    from maneuver.regress.matrix import Matrix, RunGroup, load_matrix

    inputs = args.inputs or (["regress.toml"] if Path("regress.toml").is_file() else [])
    if not inputs:
        raise b.BatchError("give a regress.toml matrix or sequence files (no ./regress.toml here)")
    matrices = [i for i in inputs if i.endswith(".toml")]
    if matrices and (len(inputs) > 1 or args.vehicles):
        raise b.BatchError("a matrix names its sequences and vehicles itself: give it alone")
    if matrices:
        path = Path(matrices[0])
        matrix, text = load_matrix(path)
        base, mpath = path.parent, str(path)
    else:
        single = len(inputs) == 1 and not glob.has_magic(inputs[0])
        matrix = Matrix(name=Path(inputs[0]).stem if single else "batch",
                        runs=[RunGroup(sequences=inputs, vehicles=args.vehicles)])
        base, mpath, text = Path.cwd(), "", ""
    _untrusted_matrix(args, matrix, base, mpath or inputs[0], text)
    if args.bench:
        matrix = matrix.model_copy(update={"runs": [r.model_copy(update={"bench": args.bench}) for r in matrix.runs]})
    return _Batch(b.expand(matrix, base, mpath, text, lab_of(args), bench_given=bool(args.bench)), matrix.name,
                  {k: t.model_dump() for k, t in matrix.tolerances.items()}, matrix.workers,
                  Path("runs") / matrix.name, matrix, mpath)


def _prestart(args) -> None:
    """Local workers' server started now: it loads while this process reads and checks the matrix."""
    if args.cluster is None and not args.dry_run and args.workers != 1:
        from maneuver.regress.fork_server import prestart

        prestart()


def cmd_regress(args, err, out) -> int:
    _prestart(args)  # before the batch's own imports: the server loads beside them
    from maneuver.regress import batch as b

    batch = _rerun(args) if args.rerun_failed is not None else _from_inputs(args)
    plan, name, tolerances, workers = batch.plan, batch.name, batch.tolerances, batch.workers
    matrix, mpath, default_out = batch.matrix, batch.matrix_path, batch.default_out
    plan.specs[:] = [replace(s, mdf=args.mdf or s.mdf, html=args.run_reports) for s in plan.specs]
    out_dir = args.out or default_out
    if args.rerun_failed is not None and out_dir.resolve() == args.rerun_failed.resolve():
        raise b.BatchError("the rerun needs its own --out folder: DIR keeps the batch it reruns")
    workers = args.workers or workers or os.cpu_count() or 1

    def progress(i: int, n: int, rec: dict) -> None:
        why = f"  {rec['message'].splitlines()[0]}" if rec["message"] and rec["verdict"] != "passed" else ""  # never cut
        out.print(f"[{i}/{n}] {rec['id']}: ", verdict_text(rec["verdict"]), why, sep="", markup=False, soft_wrap=True)

    if args.dry_run:
        return _dry_run(plan, out)
    where = args.cluster or f"{workers} local worker{'s' if workers != 1 else ''}"
    skipped = sum(r["verdict"] == "not applicable" for r in plan.decided.values())
    if not args.quiet:
        out.print(f"{name}: {len(plan.specs)} runs on {where}"
                  + (f"; {skipped} sequence-vehicle pairs not applicable" if skipped else ""), markup=False)
    wall0, started = time.perf_counter(), time.time()
    result = b.run_batch(plan, b.BatchOptions(out=out_dir, name=name, workers=workers, cluster=args.cluster,
                                              tls=_tls(args, matrix, mpath),
                                              baseline=args.baseline, update_baseline=args.update_baseline,
                                              tolerances=tolerances, progress=None if args.quiet else progress))
    wall = time.perf_counter() - wall0
    summary = (out_dir / "summary.txt").read_text(encoding="utf-8")
    if not args.quiet:
        out.print(summary.rstrip(), markup=False, highlight=False, soft_wrap=True)
    out.print("verdict: ", verdict_text(result["verdict"]), f"  {len(plan.specs)} runs in {wall:.1f} s  ->  "
              f"{out_dir}/index.html", sep="", soft_wrap=True, markup=False, highlight=False)
    from maneuver.history.hook import record_batch
    record_batch(args, out_dir, out, err, started, matrix, mpath)  # after batch.json: never changes the exit code
    return b.exit_code(result)


def _untrusted_matrix(args, matrix, base: Path, mpath: str, text: str) -> None:
    """What a matrix names that becomes a path here: its SQLite file lies inside its allowed folders
    (it is written where the matrix says), and its name names a folder (the default runs/<name>)."""
    from maneuver.cli.parser import lab_of
    from maneuver.errors import ConfigFileError
    from maneuver.params.tomlfile import locate
    from maneuver.plan.files import OutsideRoots, Roots, gate
    from maneuver.regress.names import check_id

    if matrix.db and "://" not in matrix.db and text and not (args.db or args.no_db):
        try:
            gate(matrix.db, base, Roots.of(mpath, lab_of(args).allow), "results database")
        except OutsideRoots as e:
            raise ConfigFileError(mpath, locate(text, ("db",)), str(e), "or give --db PATH|URL", source=text) from None
    if matrix.name != "batch":
        check_id(matrix.name, f"{mpath}: name")


def _tls(args, matrix, mpath: str) -> dict:
    """The certificate files for a tls:// cluster: the command line's, else the matrix's [cluster]
    table (relative to the matrix, and inside its allowed folders like every file it names)."""
    from maneuver.cli.parser import lab_of
    from maneuver.plan.files import Roots, gate

    given = {"ca": args.tls_ca, "cert": args.tls_cert, "key": args.tls_key}
    conf = getattr(matrix, "cluster", None)
    if conf is not None and mpath:
        roots = Roots.of(mpath, lab_of(args).allow)
        for k in given:
            named = getattr(conf, f"tls_{k}")
            if given[k] is None and named is not None:
                given[k] = gate(named, Path(mpath).parent, roots, f"[cluster] tls_{k}")
    return {k: str(v) for k, v in given.items() if v is not None}


def _dry_run(plan, out) -> int:
    """The batch's runs as they would go, each checked with its parameters; nothing runs."""
    from maneuver.plan import check_sequence

    worst = EXIT_OK
    specs = {s.id: s for s in plan.specs}
    for rid in plan.order:
        if rid in plan.decided:
            rec = plan.decided[rid]
            worst = EXIT_BAD if rec["verdict"] == "error" else worst
            out.print(f"{rid}: ", verdict_text(rec["verdict"]), f"  {rec['message'].splitlines()[0]}", sep="",
                      soft_wrap=True, markup=False, highlight=False)
            continue
        s = specs[rid]
        try:
            check_sequence(s.sequence, s.vehicle, s.bench, s.step_s, s.seed, s.physics_step_s,
                           variation=dict(s.variation) or None, lab=s.lab)
            out.print(f"{rid}: ok", markup=False, highlight=False, soft_wrap=True)
        except ManeuverError as e:
            worst = EXIT_BAD
            out.print(f"{rid}: ", verdict_text("error"), sep="", soft_wrap=True, markup=False)
            print_errors(e, out)
    out.print(f"{len(plan.specs)} runs, {len(plan.decided)} decided without running", markup=False)
    return worst
