"""Machine instructions a control step, counted by valgrind's callgrind: a figure a shared machine's
noise does not move (the clock's figures here vary by 30 % from one minute to the next).

    python benchmarks/instructions.py [--src DIR] [--top N] [CASE ...]

CASE is `warmup` (the robot driving HWFET's first 30 s or 90 s at a 1 ms control and physics step,
the warm-up's compact car on the single-axle bench) or `mu_split` (the mu-split start on the 4x4
bench with its hold of 8 km/h for 10 s or 40 s, at 10 ms / 1 ms); both by default. Each case runs its
short and its long variant under callgrind, with PYTHONHASHSEED=0 (the same dictionaries, the same
count to 0.1 %) and one OpenBLAS thread (callgrind would count its idle workers' spinning); the difference in instructions over the difference in control steps is what a control
step costs, start-up and checking cancelling out. `--src DIR` runs another tree's package (an earlier
commit in a worktree, its compiled modules built), for a before/after. `--top N` lists the N functions
(C functions: CPython's own and the compiled modules') that take the most of a step.

Needs valgrind (Debian: apt-get install valgrind). Instructions are not time: a cache miss or a
system call costs more than its count. They are what the compiled code removes, counted exactly.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUN = """import sys, tempfile
from pathlib import Path
from maneuver.plan import check_sequence
from maneuver.report.sinks import close_sinks, open_sinks
from maneuver.scheduler.runner import RunOptions, Runner
plan = check_sequence(Path(sys.argv[1]), timestep_s=float(sys.argv[2]), physics_step_s=float(sys.argv[3]))
with tempfile.TemporaryDirectory() as out:
    runner = Runner(plan, RunOptions(noise=True))
    sinks = open_sinks(plan, Path(out))
    res = runner.run(sinks)
    close_sinks(sinks)
print("steps", runner.k, res.verdict)
"""
WARMUP = """sequence "warm-up, {n} s of HWFET"
vehicle "compact_1l0_mt.toml"
bench single_roller_2wd

step warm_up:
    shift auto
    drive cycle "hwfet_{n}.csv"
"""


def _warmup(folder: Path, long: bool) -> tuple[Path, float, float]:
    n = 90 if long else 30
    rows = (ROOT / "src" / "maneuver" / "cycles" / "hwfet.csv").read_text().splitlines()
    (folder / f"hwfet_{n}.csv").write_text("\n".join(rows[:n + 1]) + "\n")
    shutil.copy(ROOT / "vehicles" / "compact_1l0_mt.toml", folder)
    seq = folder / f"warmup_{n}.mnv"
    seq.write_text(WARMUP.format(n=n))
    return seq, 0.001, 0.001


def _mu_split(folder: Path, long: bool) -> tuple[Path, float, float]:
    text = (ROOT / "sequences" / "mu_split.mnv").read_text().replace('"../vehicles/', '"')
    if long:
        text = text.replace("hold 8 km/h for 10 s", "hold 8 km/h for 40 s")
    shutil.copy(ROOT / "vehicles" / "awd_suv_ev.toml", folder)
    seq = folder / f"mu_split_{'long' if long else 'short'}.mnv"
    seq.write_text(text)
    return seq, 0.01, 0.001


CASES = {"warmup": _warmup, "mu_split": _mu_split}


def _count(seq: Path, dt: float, h: float, src: Path, out: Path) -> tuple[int, int]:
    """(control steps, instructions) of one run under callgrind."""
    # one OpenBLAS thread: its idle workers spin, and callgrind counts a spinning thread's instructions
    # (2,000-3,000 a step, by the moment's scheduling) as the run's
    env = {**os.environ, "PYTHONHASHSEED": "0", "PYTHONPATH": str(src), "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-c", RUN,
                           str(seq), str(dt), str(h)], env=env, cwd=seq.parent, capture_output=True, text=True)
    steps = re.search(r"^steps (\d+)", proc.stdout, re.M)
    ir = re.search(r"Collected : (\d+)", proc.stderr)
    if proc.returncode or not steps or not ir:
        sys.exit(f"the run under callgrind failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return int(steps.group(1)), int(ir.group(1))


def _functions(out: Path) -> dict[str, int]:
    """Each function's own instructions in a callgrind output."""
    text = subprocess.run(["callgrind_annotate", "--threshold=100", str(out)], capture_output=True, text=True).stdout
    costs: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+) \([ \d.]+%\)\s+(.*?)(?: \[.*\])?$", line)
        if m and "PROGRAM TOTALS" not in line:
            name = m.group(2).split(":")[-1]
            costs[name] = costs.get(name, 0) + int(m.group(1).replace(",", ""))
    return costs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="*", metavar="CASE", help=f"of {', '.join(CASES)} (default: all)")
    ap.add_argument("--src", type=Path, default=ROOT / "src", help="the package's folder (default: this tree's)")
    ap.add_argument("--top", type=int, default=0, help="list the N functions that take the most of a step")
    args = ap.parse_args()
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        sys.exit(f"unknown case {unknown[0]!r}: the cases are {', '.join(CASES)}")
    if shutil.which("valgrind") is None:
        sys.exit("valgrind is not installed (Debian: apt-get install valgrind)")
    print(f"package: {args.src}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name in args.cases or CASES:
            (short, dt, h), (long, _, _) = CASES[name](folder, False), CASES[name](folder, True)
            k1, i1 = _count(short, dt, h, args.src, folder / f"{name}.short.out")
            k2, i2 = _count(long, dt, h, args.src, folder / f"{name}.long.out")
            print(f"{name} ({dt * 1000:g} ms / {h * 1000:g} ms): {(i2 - i1) / (k2 - k1):,.0f} instructions a control "
                  f"step ({k2 - k1} steps between the two runs)")
            if args.top:
                a, b = _functions(folder / f"{name}.short.out"), _functions(folder / f"{name}.long.out")
                per = sorted((((b.get(f, 0) - a.get(f, 0)) / (k2 - k1)), f) for f in set(a) | set(b))[::-1]
                for x, f in per[:args.top]:
                    print(f"  {x:9,.0f}  {f}")


if __name__ == "__main__":
    main()
