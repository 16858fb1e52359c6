"""A batch: expand a matrix into runs, run them, merge their folders, compare with a baseline.

A sequence-vehicle pair that the checker refuses, although the sequence checks with its own
vehicle and the vehicle file is valid, is "not applicable" (a cornering test on a front-driven
car): listed with the checker's reason, not run, not a failure. A sequence or vehicle that is
wrong in itself is an error of the batch.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from maneuver.errors import ConfigFileError, ManeuverError, SourceError, SourceErrors, Span, render
from maneuver.limits import MAX_BATCH_RUNS
from maneuver.params.lab import Lab
from maneuver.plan.files import OutsideRoots, Roots, gate, owns_real_bench
from maneuver.plan import variation as variation_m
from maneuver.regress import baseline as baseline_m
from maneuver.regress import executors
from maneuver.regress.figures import key_figures
from maneuver.regress.matrix import Matrix, RunGroup, Tolerance, group_variations, locate_key, pattern_span, tolerance_for
from maneuver.regress.names import MARKER, UnsafeName, check_id, outcome_problem
from maneuver.record.verdicts import EXIT_CODES, worst as worst_of
from maneuver.regress.outputs import SCHEMA, studies, write_outputs
from maneuver.regress.paths import named_files
from maneuver.regress.spec import RunSpec
from maneuver.regress.worker import outcome
from maneuver.stopping import held


class BatchError(ManeuverError):
    pass


def _bench_ref(bench: str | None, base: Path, lab: Lab, where: Callable[[str], ConfigFileError] | None) -> str | None:
    """A bench file named in the matrix is relative to the matrix's folder; a name stays a name. A
    matrix names a bench as a sequence does: one of the lab's, and a real one only if the lab lists
    it (`where`: the matrix's located error; None: the bench is the command line's)."""
    if bench is None:
        return None
    if where is not None:
        from maneuver.params.bench import load_bench, resolve_bench
        from maneuver.model.benches import bench_kind

        try:
            path = gate(resolve_bench(bench, base, lab.benches), Path(), Roots.benches(lab.benches), "bench file")
            kind = bench_kind(load_bench(path).kind) if path.is_file() else None
        except OutsideRoots as e:
            raise where(str(e)) from None
        except ManeuverError:
            kind = None  # the checker says what is wrong with it, at the sequence's line
        if kind is not None and kind.real_time and bench not in lab.real_benches and path.stem not in lab.real_benches:
            raise where(f"'{bench}' is a real bench ({kind.name}): a matrix names it only if the lab's configuration "
                        f"lists it (real_benches), else give --bench {bench}")
    if not (bench.endswith(".toml") or "/" in bench) or Path(bench).is_absolute():
        return bench
    return str((base / bench).resolve())


def _record(spec: RunSpec, verdict: str, message: str) -> dict:
    return {"id": spec.id, "spec": spec.record(), "verdict": verdict, "message": message, "folder": None,
            "report": False, "figures": {}}


def _run_id(stem: str, source: str) -> str:
    """A run's id, made from file names: it must be able to name its folder."""
    try:
        return check_id(stem, source)
    except UnsafeName as e:
        raise BatchError(f"{e}; rename the file") from None


@dataclass
class Planned:
    """The runs of a batch in their order: specs to run, and records decided without running."""

    order: list[str]
    specs: list[RunSpec]
    decided: dict[str, dict]


def expand(matrix: Matrix, base: Path, matrix_path: str = "", matrix_text: str = "", lab: Lab | None = None,
           bench_given: bool = False) -> Planned:
    """Every run of the matrix in its order, each checked: to run, or decided without running.
    A matrix file (`matrix_path`) is untrusted as a sequence is: what it names lies inside its
    project folder, the shipped data or the lab's allowed folders, and its bench is one of the lab's
    (unless `bench_given`: the command line's --bench replaced it)."""
    lab = lab or Lab()
    roots = Roots.of(matrix_path, lab.allow) if matrix_path else None
    ex = _Expander(base, matrix_path, lab, matrix_text)
    for gi, group in enumerate(matrix.runs):
        ex.group = gi

        def where(key: str, gi: int = gi) -> Callable[..., ConfigFileError]:
            return lambda msg, pattern="": ConfigFileError(matrix_path, pattern_span(matrix_text, gi, key, pattern),
                                                           msg, source=matrix_text)

        extra = group_variations(group, gi, matrix_path, matrix_text)
        has_file = bool(matrix_path and matrix_text)
        vehicles = named_files(group.vehicles, base, "vehicle file", roots, where("vehicles") if has_file else None,
                               ".toml", BatchError) if group.vehicles else [None]
        bench_where = where("bench") if matrix_path and not bench_given else None
        group = group.model_copy(update={"bench": _bench_ref(group.bench, base, lab, bench_where)})
        for sp in named_files(group.sequences, base, "sequence file", roots, where("sequences") if has_file else None,
                              ".mnv", BatchError):
            ex.sequence(sp, group, vehicles, extra)
    return ex.plan


class _Expander:
    def __init__(self, base: Path, matrix_path: str, lab: Lab, matrix_text: str = ""):
        self.base, self.matrix_path, self.lab = base, matrix_path, lab
        self.matrix = (matrix_path, matrix_text)
        self.group = 0  # the matrix's group being expanded
        self.plan = Planned([], [], {})
        self.seen: set[str] = set()

    def where(self, key: str) -> Callable[[str], Span | None]:
        """Where the current group writes a pattern of `key`, if the batch has a matrix file."""
        gi, (path, text) = self.group, self.matrix
        return lambda p: pattern_span(text, gi, key, p) if path and text else None

    def fail(self, message: str, key: str = "sequences", pattern: str = "") -> None:
        """An error of the matrix at the current group's `key` (a BatchError without a matrix file)."""
        span = self.where(key)(pattern)
        if span is None:
            raise BatchError(message)
        raise ConfigFileError(self.matrix[0], span, message, source=self.matrix[1])

    def add(self, spec: RunSpec, record: dict | None = None) -> None:
        plan = self.plan
        if spec.id in self.seen:
            excluded = plan.decided.get(spec.id, {}).get("message", "").startswith("excluded by the matrix")
            if not excluded:
                self.fail(f"the run '{spec.id}' is in the matrix twice", pattern=Path(spec.sequence).name)
            del plan.decided[spec.id]  # a later group runs what an earlier one excluded
            plan.order.remove(spec.id)
        self.seen.add(spec.id)
        plan.order.append(spec.id)
        if record is None:
            plan.specs.append(spec)
        else:
            plan.decided[spec.id] = record

    def refused(self, seq, vehicle: str | None, group: RunGroup, short: bool = False, variation=None) -> str | None:
        from maneuver.plan import check_model

        try:
            check_model(seq, vehicle, group.bench, seed=group.seed, variation=variation, lab=self.lab)
            return None
        except (SourceError, SourceErrors) as e:
            first = e.errors[0] if isinstance(e, SourceErrors) else e
            return f"{first.message} (line {first.span.line})" if short else render(e)
        except ManeuverError as e:
            return str(e)

    def sequence(self, sp: str, group: RunGroup, vehicles: list, extra) -> None:
        """One sequence of a group against each of its vehicles."""
        from maneuver.dsl.parser import parse_file

        stem = _run_id(Path(sp).stem, sp)
        common = dict(sequence=sp, bench=group.bench, seed=group.seed, noise=group.noise, lab=self.lab,
                      answers=tuple(group.answers.items()))
        try:
            seq = parse_file(sp)
        except ManeuverError as e:
            return self.add(RunSpec(stem, **common), _record(RunSpec(stem, **common), "error", render(e)))
        if seq.vehicle is None and group.vehicles:
            # a sequence that names no vehicle is sound if one of the group's vehicles passes
            tried = [self.refused(seq, vp, group) for vp in vehicles]
            own = None if None in tried else tried[0]
        else:
            own = self.refused(seq, None, group)
        if own is not None:
            return self.add(RunSpec(stem, **common), _record(RunSpec(stem, **common), "error", own))
        unloaded = seq.vehicle is not None and seq.vehicle.value is None
        for vp in [None] if unloaded else vehicles:
            rid = _run_id(stem + (f"__{Path(vp).stem}" if vp else ""), vp or sp)
            self.pair(RunSpec(rid, vehicle=vp, **common), seq, vp, group, extra)

    def pair(self, spec: RunSpec, seq, vp: str | None, group: RunGroup, extra) -> None:
        """A sequence-vehicle pair: excluded, not applicable, an error, one run, or a study's runs."""
        from maneuver.params.vehicle import load_vehicle

        why = group.excluded(spec.id)
        if why is not None:
            return self.add(spec, _record(spec, "not applicable", f"excluded by the matrix: {why}"))
        if vp is not None:
            try:
                load_vehicle(vp)
            except ManeuverError as e:
                return self.add(spec, _record(spec, "error", render(e)))
            why = self.refused(seq, vp, group, short=True)
            if why is not None:
                return self.add(spec, _record(spec, "not applicable", why))
        variations = seq.variations + extra
        try:
            sets = variation_m.expand(variations, frozenset(p.name for p in seq.params))
        except variation_m.VariationError as e:
            return self.add(spec, _record(spec, "error", f"{spec.sequence}: {e.message}"))
        if not variations:
            return self.add(spec)
        if len(self.plan.order) + len(sets) > MAX_BATCH_RUNS:  # before making a run of each
            self.fail(f"the batch has more than {MAX_BATCH_RUNS} runs with the {len(sets)} of '{spec.id}' "
                      "(limit MAX_BATCH_RUNS, all studies summed)", "vary" if group.vary else
                      "sample" if group.sample else "sequences")
        # the matrix's parameters on this pair: a parameter that has no effect here, or a
        # value out of range, is each run's error, kept with its parameters for a rerun
        first = self.refused(seq, vp, group, short=True, variation=sets[0].as_dict()) if extra else None
        car = load_vehicle(vp) if vp else None
        for ps in sets:
            run = replace(spec, id=f"{spec.id}__{ps.index:04d}", variation=ps.values, study=spec.id, sample=ps.sample)
            problem = first or (_out_of_range(car, ps) if extra and car is not None else None)
            self.add(run, None if problem is None else _record(run, "error", f"{self.matrix_path}: {problem}"))


def _out_of_range(car, ps) -> str | None:
    from maneuver.params import overrides

    try:
        overrides.apply(car, {k: v for k, v in ps.as_dict().items() if "." in k})  # a sequence's `param`s have no dot
        return None
    except overrides.OverrideError as e:
        return (f"sample {ps.sample + 1}: " if ps.sample is not None else "") + e.message


@dataclass
class BatchOptions:
    out: Path
    name: str = "batch"
    workers: int = 1
    cluster: str | None = None  # tcp://HOST:PORT (or tls://) of a Dask scheduler
    tls: dict | None = None  # with tls://: the certificate files, {"ca", "cert", "key"} (executors.cluster_security)
    baseline: Path | None = None
    update_baseline: bool = False
    tolerances: dict | None = None  # matrix [tolerances], as plain data (it goes into batch.json)
    progress: Callable[[int, int, dict], None] | None = None


def _tolerance(tolerances: dict | None) -> Callable[[str], Tolerance]:
    parsed = {k: Tolerance(**v) for k, v in (tolerances or {}).items()}
    return lambda figure: tolerance_for(parsed, figure)


def run_batch(plan: Planned, opt: BatchOptions) -> dict:
    """Run what is planned and write the merged folder; returns batch.json's content."""
    out = opt.out
    # what can refuse the batch does so before anything is deleted or run
    if opt.baseline is not None and not (opt.update_baseline and not (opt.baseline / "baseline.json").exists()):
        baseline_m.load_baseline(opt.baseline)
    if opt.cluster and "://" not in opt.cluster:
        raise BatchError(f"--cluster {opt.cluster}: give the scheduler's address as tcp://HOST:PORT")
    if opt.cluster:
        executors.cluster_security(opt.cluster, opt.tls)  # wrong certificates refuse the batch before it starts
    _clear_folder(out)
    merge = _Merge(plan, opt)
    context = page_context(time.time())
    wall0 = time.perf_counter()
    interrupted = None
    try:
        if opt.cluster:
            executors.run_dask(plan.specs, opt.cluster, merge.done, opt.tls)
        else:
            executors.run_local(plan.specs, opt.workers, merge.done)
    except KeyboardInterrupt as e:  # the batch stops; what finished is kept and merged
        interrupted = getattr(e, "reason", "interrupted")
    wall = time.perf_counter() - wall0
    while True:  # a signal's handler may run late (stopping.held): one landing before the region below counts
        try:
            with held(then_stop=False):  # a stop from here on leaves nothing to stop, and no file half
                batch = _conclude(_records(plan, merge, interrupted), opt, interrupted)
                write_outputs(out, batch, context)
                (out / "timing.json").write_text(json.dumps({  # wall-clock figures: not the batch's result
                    "wall_s": round(wall, 3), "workers": opt.workers, "cluster": opt.cluster,
                    "cpu_count": os.cpu_count(), "runs": dict(sorted(merge.walls.items()))}, indent=1) + "\n",
                    encoding="utf-8")
            return batch
        except KeyboardInterrupt as e:
            interrupted = interrupted or getattr(e, "reason", "interrupted")


def _records(plan: Planned, merge: _Merge, interrupted: str | None) -> list[dict]:
    """Every run's record in the matrix's order; a batch stopped: the runs it did not finish, aborted."""
    return [merge.records[rid] if rid in merge.records or interrupted is None else
            _record(merge.by_id[rid], "aborted", f"not run: the batch was {interrupted}") for rid in plan.order]


def page_context(started_epoch_s: float) -> dict:
    """What index.html's header says besides the batch (and batch.json does not: it stays the same
    bytes from run to run): when the batch started, the software, the host."""
    from datetime import datetime, timezone

    from maneuver import __version__

    when = datetime.fromtimestamp(started_epoch_s, timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return {"date": when, "version": __version__, "host": socket.gethostname()}


def _clear_folder(out: Path) -> None:
    """An earlier batch in this folder: none of its files may be mistaken for this one's. Only a
    folder maneuver made for a batch (it holds the marker) is cleared; any other that is not empty
    is refused, so that `--out` on the wrong folder deletes nothing."""
    if out.exists() and not out.is_dir():
        raise BatchError(f"{out}: not a folder; give another --out")
    if out.is_dir() and any(out.iterdir()):
        if not (out / MARKER).is_file() and not _earlier_batch(out):
            raise BatchError(f"{out} is not a batch folder maneuver made (it is not empty, and has no {MARKER} "
                             "nor batch.json): give a new or an empty --out folder")
        shutil.rmtree(out / "runs", ignore_errors=True)
        for name in ("batch.json", "summary.txt", "junit.xml", "index.html", "timing.json"):
            (out / name).unlink(missing_ok=True)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    (out / MARKER).write_text("a batch folder of maneuver regress: `regress --out` may clear it\n", encoding="utf-8")


def _earlier_batch(out: Path) -> bool:
    """A batch folder of a maneuver from before the marker: its batch.json says so."""
    try:
        return json.loads((out / "batch.json").read_text(encoding="utf-8")).get("schema") == SCHEMA
    except (OSError, ValueError, AttributeError):
        return False


class _Merge:
    """The runs' outcomes as they come back: each run's files into its folder, its record kept."""

    def __init__(self, plan: Planned, opt: BatchOptions):
        self.opt = opt
        self.records = dict(plan.decided)
        self.by_id = {s.id: s for s in plan.specs}
        self.walls: dict[str, float] = {}
        self.total = len(plan.specs)
        self.done = held()(self._done)  # a stop waits until the run's files are written

    def _done(self, res: dict, spec: RunSpec | None = None) -> None:
        """One outcome; `spec`: the run it was asked for (a Dask worker's answer is checked against
        it: a worker is not trusted to name the run or its files)."""
        spec = spec if spec is not None else self.by_id.get(res.get("id") if isinstance(res, dict) else None)
        if spec is None:
            return  # an answer for no run of this batch
        problem = outcome_problem(res, spec.id)
        if problem is not None:
            res = outcome(spec, "error", f"the worker's answer was refused: {problem}")
        rec = _record(spec, res["verdict"], res["message"])
        if res["files"]:
            folder = self.opt.out / "runs" / spec.id
            folder.mkdir(parents=True, exist_ok=True)
            for name, data in res["files"].items():
                (folder / name).write_bytes(data)
            rec["folder"] = f"runs/{spec.id}"
            rec["report"] = "report.html" in res["files"]
            if "result.json" in res["files"]:
                rec["figures"] = key_figures(json.loads(res["files"]["result.json"]))
        self.records[spec.id] = rec
        self.walls[spec.id] = round(float(res.get("wall_s", 0.0)), 3)
        if self.opt.progress:
            self.opt.progress(len(self.walls), self.total, rec)


def _conclude(runs: list[dict], opt: BatchOptions, interrupted: str | None) -> dict:
    """batch.json's content: the runs, the studies, the baseline's judgement, counts and verdict."""
    batch = {"schema": SCHEMA, "name": opt.name, "tolerances": opt.tolerances or {}, "runs": runs,
             "studies": studies(runs), "baseline": None, "interrupted": interrupted}
    if (opt.baseline is not None or opt.update_baseline) and interrupted is None:
        _baseline(batch, opt)
    elif opt.baseline is not None or opt.update_baseline:  # an interrupted batch neither judges nor replaces one
        batch["baseline"] = {"skipped": f"the batch was {interrupted}: the baseline was neither compared nor written"}
    counts: dict[str, int] = {}
    for r in runs:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    drifted = bool(batch["baseline"] and batch["baseline"].get("drifts") and not opt.update_baseline)
    # an interrupted batch is aborted, whatever its runs gave: it did not do what it was asked
    worst = worst_of([r["verdict"] for r in runs] + (["drifted"] if drifted else [])
                     + (["aborted"] if interrupted else []))
    batch["counts"] = counts
    batch["verdict"] = "passed" if worst == "not applicable" else worst
    return batch


def _baseline(batch: dict, opt: BatchOptions) -> None:
    # a run that was aborted or could not start has no figures a baseline could hold
    figures = {r["id"]: r["figures"] for r in batch["runs"] if r["figures"] and r["verdict"] in ("passed", "failed")}
    folder = opt.baseline if opt.baseline is not None else opt.out
    old: dict = {}
    if opt.baseline is not None:
        if opt.update_baseline and not (folder / "baseline.json").is_file():
            old = {}
        else:
            old = baseline_m.load_baseline(folder)
    if old:
        batch["baseline"] = {"folder": str(folder), **baseline_m.compare(old, figures, _tolerance(opt.tolerances))}
    if opt.update_baseline:
        baseline_m.write_baseline(folder, {**old, **figures})
        if batch["baseline"] is not None:
            batch["baseline"]["updated"] = True


def exit_code(batch: dict) -> int:
    return EXIT_CODES[batch["verdict"]]


def rerun_plan(folder: Path, lab: Lab | None = None) -> tuple[Planned, dict]:
    """The runs of an earlier batch that did not pass, to run again exactly as they were. batch.json
    is read as untrusted: each id must name a folder, each sequence be a .mnv file, and its vehicle
    and bench lie where the sequence itself could name them; the lab is this command's."""
    lab = lab or Lab()
    record = folder / "batch.json"
    batch = baseline_m.read_record(folder, "batch.json", SCHEMA, "not a batch's output folder")
    try:
        again = [r for r in batch["runs"] if r["verdict"] not in ("passed", "not applicable")]
        specs = [replace(RunSpec.from_dict({k: v for k, v in r["spec"].items() if k != "lab"}), lab=lab) for r in again]
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise BatchError(f"{record} is not a batch's record ({type(e).__name__}: {e})") from None
    for s in specs:
        _trusted_again(s, record)
    if len({s.id for s in specs}) != len(specs):
        raise BatchError(f"{record}: a run id is there twice")
    return Planned([s.id for s in specs], specs, {}), batch


def _trusted_again(spec: RunSpec, record: Path) -> None:
    """A run read back from batch.json goes no further than the sequence could go itself."""
    try:
        check_id(spec.id, str(record))
        if not isinstance(spec.sequence, str) or not spec.sequence.endswith(".mnv"):
            raise BatchError(f"{record}: the run '{spec.id}' names no .mnv sequence")
        # the sequence too must lie where the batch could have named it: inside the batch folder's
        # project (its folder and parents up to regress.toml or .maneuver) or the lab's folders
        gate(spec.sequence, Path(), Roots.of(record, spec.lab.allow), "sequence file")
        roots = Roots.of(spec.sequence, spec.lab.allow)
        if spec.vehicle is not None:
            gate(spec.vehicle, Path(), roots, "vehicle file")
        if spec.bench is not None and (spec.bench.endswith(".toml") or "/" in spec.bench):
            gate(spec.bench, Path(), Roots.benches(spec.lab.benches), "bench file")
        if spec.bench is not None:
            _no_real_bench_unless_listed(spec, record)
    except (UnsafeName, OutsideRoots) as e:
        raise BatchError(f"{record}: {e}") from None


def _no_real_bench_unless_listed(spec: RunSpec, record: Path) -> None:
    """A real bench (CAN) a batch.json names is used again only if it is the lab's: the file is not
    the operator's command line."""
    from maneuver.model.benches import bench_kind
    from maneuver.params.bench import load_bench, resolve_bench

    path = resolve_bench(spec.bench, None, spec.lab.benches)
    try:
        real = bench_kind(load_bench(path).kind).real_time
    except (ManeuverError, OSError):
        return  # the run's own check says what is wrong with it
    if real and not owns_real_bench(spec.lab, spec.bench, path):  # the rule a sequence's bench is held to
        raise BatchError(f"{record}: the run '{spec.id}' names a real bench ({spec.bench}); a rerun uses one "
                         "only if it is the lab's (listed in real_benches, or in the lab's benches folder)")
