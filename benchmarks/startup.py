"""What a person waits for at the terminal (docs/performance.md, issue 16 items 1 and 2).

    python benchmarks/startup.py [SEQUENCE] [--repeat 5] [--phases-only] [--before REV]

For the shipped coastdown (or SEQUENCE), the median wall and CPU time of `--repeat` fresh processes of
- `maneuver --version`,
- `maneuver check SEQUENCE` (the editor's check on save: target under 0.5 s),
- `maneuver run SEQUENCE` into a temporary folder (its progress lines and summary to a pipe), with
  report.html and the run's history record (into a temporary database), as a user types it (target
  under 2 s);
then, in one more fresh process, where the time of a run goes: the imports, the check, the run itself,
each report, the history record. The bare Python reference loop of benchmarks/realtime.py is timed first
and last, so that figures from a loaded machine can be scaled (the machine is shared and drifts).
`--before REV` measures the sources of a git revision too (exported to a temporary folder, with this
tree's compiled hot-loop modules where their sources are the same), each command in alternation with
this tree's, so that both see the same machine.
The lark parser tables are cached in the user's cache folder (dsl/grammar.py): the first check after
a grammar change builds them (about 0.3 s more); the first process here warms the cache.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from realtime import ROOT, bare_loop_steps_per_s, hot_loop_state  # noqa: E402

# One fresh process through the same calls `maneuver run` makes (cli/run.py), timed phase by phase.
_PHASES = r"""
import json, sys, time
from pathlib import Path
now = lambda: (time.perf_counter(), time.process_time())
t = [now()]
from maneuver.plan import check_sequence
t.append(now())
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
t.append(now())
plan = check_sequence(Path(sys.argv[1]))
t.append(now())
out = Path(sys.argv[2])
result = run_plan(plan, out, RunOptions())
t.append(now())
since = lambda a, b: [b[0] - a[0], b[1] - a[1]]
phases = {"import the checker": since(t[0], t[1]), "import the runner": since(t[1], t[2]),
          "check": since(t[2], t[3]), "run (simulate, record, result.json)": since(t[3], t[4])}
from maneuver.report.reports import write_reports
for name in ("report.html", "junit.xml", "recording.mf4"):
    t0 = now()
    write_reports(out, (name,))
    phases[name if name == "report.html" else f"{name} (when asked for)"] = since(t0, now())
from maneuver.history.hook import record_run
import argparse, io
from rich.console import Console
args = argparse.Namespace(db=sys.argv[3], no_db=False, file=Path(sys.argv[1]), vehicle=None, quiet=True)
t0 = now()
record_run(args, out, Console(file=io.StringIO()), Console(file=io.StringIO()), time.time(), 0.0)
phases["history record (sqlite)"] = since(t0, now())
print(json.dumps({"phases": phases, "simulated_s": result.duration_s}))
"""


def wall(cmd: list[str], env: dict) -> tuple[float, float]:
    """-> (wall s, CPU s) of one fresh process. The CPU time (user + system, the process's own) is
    much less sensitive to other people's work on the machine than the wall time."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    elapsed = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return elapsed, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def export_revision(rev: str, dest: Path) -> Path:
    """The revision's src/ in dest, with this tree's compiled modules where its sources are the same."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src"], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    for so in (ROOT / "src").rglob("*.so"):
        rel = so.relative_to(ROOT)
        stem = rel.with_name(rel.name.split(".")[0])
        if all((dest / stem.with_suffix(x)).is_file()
               and (ROOT / stem.with_suffix(x)).read_bytes() == (dest / stem.with_suffix(x)).read_bytes()
               for x in (".py", ".pxd") if (ROOT / stem.with_suffix(x)).is_file()):  # a module it has, unchanged
            (dest / rel).write_bytes(so.read_bytes())
    return dest / "src"


def commands(seq: str, tmp: Path, db: str) -> list[tuple[str, list[str]]]:
    mnv = [sys.executable, "-m", "maneuver"]
    return [("maneuver --version", mnv + ["--version"]),
            (f"maneuver check {seq}", mnv + ["check", seq]),
            (f"maneuver run {seq}", mnv + ["run", seq, "--out", str(tmp / "cli"), "--db", db])]


def phases(seq: str, out: Path, db: str, env: dict) -> dict:
    done = subprocess.run([sys.executable, "-c", _PHASES, seq, str(out), db], cwd=ROOT, env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("sequence", nargs="?", default="sequences/coastdown.mnv")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--phases-only", action="store_true")
    ap.add_argument("--before", metavar="REV", help="also measure this git revision's sources")
    args = ap.parse_args()
    print(f"hot loop: {hot_loop_state()}")
    print(f"reference before: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        db = str(tmp / "history.sqlite")
        trees = {"this tree": dict(os.environ, PYTHONPATH=str(ROOT / "src"))}
        if args.before:
            (tmp / "before").mkdir()
            trees[args.before] = dict(os.environ, PYTHONPATH=str(export_revision(args.before, tmp / "before")))
        for env in trees.values():
            wall(commands(args.sequence, tmp, db)[1][1], env)  # warms the parser cache and the .pyc files
        if not args.phases_only:
            print(f"median of {args.repeat} fresh processes, wall (min - max) and CPU, {' / '.join(trees)}:")
            for label, cmd in commands(args.sequence, tmp, db):
                runs: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
                for _ in range(args.repeat):  # in alternation: both trees see the same machine
                    for name, env in trees.items():
                        runs[name].append(wall(cmd, env))
                cells = [f"{statistics.median(w for w, _ in t):5.2f} s ({min(w for w, _ in t):.2f} - "
                         f"{max(w for w, _ in t):.2f}), CPU {statistics.median(c for _, c in t):5.2f} s"
                         for t in runs.values()]
                print(f"  {label:<42} " + "  /  ".join(cells))
        recs = {name: phases(args.sequence, tmp / f"phases{i}", db, env) for i, (name, env) in enumerate(trees.items())}
    sim = next(iter(recs.values()))["simulated_s"]
    print(f"where a run's time goes (one fresh process, {sim:.0f} s simulated), wall and CPU, {' / '.join(trees)}:")
    for name in next(iter(recs.values()))["phases"]:
        print(f"  {name:<42} " + "  /  ".join("{:6.3f} s, CPU {:6.3f} s".format(*r["phases"].get(name, (0, 0)))
                                              for r in recs.values()))
    print(f"reference after: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")


if __name__ == "__main__":
    main()
