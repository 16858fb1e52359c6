"""What a person waits for at the terminal (docs/performance.md, issue 16 items 1 and 2).

    python benchmarks/startup.py [SEQUENCE] [--repeat 5] [--phases-only]

For the shipped coastdown (or SEQUENCE), the median wall time of `--repeat` fresh processes of
- `maneuver --version`,
- `maneuver check SEQUENCE` (the editor's check on save: target under 0.5 s),
- `maneuver run SEQUENCE --quiet` into a temporary folder, report.html and the run's history record
  included, as a user types it (target under 2 s);
then, in one more fresh process, where the time of a run goes: the imports, the check, the run itself,
each report, the history record. The bare Python reference loop of benchmarks/realtime.py is timed first
and last, so that figures from a loaded machine can be scaled (the machine is shared and drifts).
The lark parser tables are cached in the user's cache folder (dsl/grammar.py): the first check after
a grammar change builds them (about 0.3 s more); the first process here warms the cache.
"""

from __future__ import annotations

import argparse
import json
import os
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
t = [time.perf_counter()]
from maneuver.plan import check_sequence
t.append(time.perf_counter())
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
t.append(time.perf_counter())
plan = check_sequence(Path(sys.argv[1]))
t.append(time.perf_counter())
out = Path(sys.argv[2])
result = run_plan(plan, out, RunOptions())
t.append(time.perf_counter())
from maneuver.report.reports import write_reports
phases = {"import the checker": t[1] - t[0], "import the runner": t[2] - t[1], "check": t[3] - t[2],
          "run (simulate, record, result.json)": t[4] - t[3]}
for name in ("report.html", "junit.xml", "recording.mf4"):
    t0 = time.perf_counter()
    status = write_reports(out, (name,))
    phases[f"{name} (when asked for)" if name != "report.html" else name] = time.perf_counter() - t0
from maneuver.history.hook import record_run
import argparse, io
from rich.console import Console
args = argparse.Namespace(db=sys.argv[3], no_db=False, file=Path(sys.argv[1]), vehicle=None, quiet=True)
t0 = time.perf_counter()
record_run(args, out, Console(file=io.StringIO()), Console(file=io.StringIO()), time.time(), 0.0)
phases["history record (sqlite)"] = time.perf_counter() - t0
print(json.dumps({"phases": phases, "simulated_s": result.duration_s}))
"""


def wall(cmd: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0


def median_wall(cmd: list[str], env: dict, repeat: int) -> tuple[float, float, float]:
    times = sorted(wall(cmd, env) for _ in range(repeat))
    return statistics.median(times), times[0], times[-1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("sequence", nargs="?", default="sequences/coastdown.mnv")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--phases-only", action="store_true")
    args = ap.parse_args()
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="")
    mnv = [sys.executable, "-m", "maneuver"]
    print(f"hot loop: {hot_loop_state()}")
    print(f"reference before: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")
    with tempfile.TemporaryDirectory() as tmp:
        db = str(Path(tmp) / "history.sqlite")
        wall(mnv + ["check", args.sequence], env)  # warms the parser cache and the .pyc files
        if not args.phases_only:
            print(f"median of {args.repeat} fresh processes (min - max):")
            for label, cmd in (("maneuver --version", mnv + ["--version"]),
                               (f"maneuver check {args.sequence}", mnv + ["check", args.sequence]),
                               (f"maneuver run {args.sequence}", mnv + ["run", args.sequence, "--quiet", "--out",
                                                                         str(Path(tmp) / "cli"), "--db", db])):
                med, lo, hi = median_wall(cmd, env, args.repeat)
                print(f"  {label:<45} {med:6.2f} s  ({lo:.2f} - {hi:.2f})")
        out = subprocess.run([sys.executable, "-c", _PHASES, args.sequence, str(Path(tmp) / "phases"), db],
                             cwd=ROOT, env=env, capture_output=True, text=True, check=True)
        rec = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"where a run's time goes (one fresh process, {rec['simulated_s']:.0f} s simulated):")
    for name, s in rec["phases"].items():
        print(f"  {name:<45} {s:6.3f} s")
    print(f"reference after: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")


if __name__ == "__main__":
    main()
