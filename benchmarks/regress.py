"""Batch throughput: the shipped nightly batch and a Monte Carlo study, on 1 and 2 local workers and
on a Dask cluster of 2 worker processes on this machine (docs/performance.md, "Batches").

    python benchmarks/regress.py [nightly] [study] [mc] [dask]      # default: all four

Each batch runs through `maneuver regress` into a temporary folder; the wall time is the command's
own (start-up, checking, running, merging), and runs per hour count the runs that ran. `mc`: the
shipped Monte Carlo study (100 draws) and the same study with 1000 draws, on 2 local workers, as
samples per second (issue 16 item 7); the machine reference is measured before each.
MC_DRAWS=100 (a comma-separated list) runs only those sizes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "sequences" / "studies" / "losses_monte_carlo.mnv"


CPU = {}  # batch folder -> CPU seconds of the batch's processes (the command, its fork server, its workers)


def _tree_cpu(root: int, seen: dict[int, float]) -> None:
    """The CPU seconds so far of `root` and its descendants, from /proc (Linux), into seen[pid]."""
    tick = os.sysconf("SC_CLK_TCK")
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
        except OSError:
            continue
        f = stat[stat.rindex(")") + 2:].split()
        kids.setdefault(int(f[1]), []).append(int(d))
        if int(d) in seen or int(f[1]) in seen or int(d) == root:
            seen[int(d)] = max(seen.get(int(d), 0.0), (int(f[11]) + int(f[12])) / tick)
    stack = [root]
    while stack:  # descendants that appeared since the last look
        pid = stack.pop()
        for k in kids.get(pid, []):
            if k not in seen:
                seen[k] = 0.0
            stack.append(k)


def regress(args: list[str], out: Path) -> tuple[float, dict]:
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "maneuver", "regress", *args, "--out", str(out), "--quiet",
                             "--no-db"], cwd=ROOT, stdout=subprocess.DEVNULL)
    seen: dict[int, float] = {}
    while proc.poll() is None:
        if sys.platform == "linux":
            _tree_cpu(proc.pid, seen)
        time.sleep(0.05)
    wall = time.perf_counter() - t0
    CPU[out] = sum(seen.values())
    return wall, json.loads((out / "batch.json").read_text())


def ran(batch: dict) -> int:
    return sum(r["verdict"] not in ("not applicable",) and r["folder"] is not None for r in batch["runs"])


def simulated_s(out: Path, batch: dict) -> float:
    return sum(json.loads((out / r["folder"] / "result.json").read_text())["duration_s"]
               for r in batch["runs"] if r["folder"])


def line(what: str, workers: str, wall: float, n: int, sim: float, unit: str = "runs") -> None:
    print(f"| {what} | {workers} | {n} | {wall:.1f} | {n / wall * 3600:.0f} {unit}/h ({n / wall:.2f}/s) | "
          f"{sim / wall:.0f} |", flush=True)


def study_of(n: int, folder: Path) -> Path:
    """The shipped study with `n` draws, in a project folder of its own (a `.maneuver` marker, the
    study's vehicle file beside it): a sequence reads files inside its project only."""
    project = folder / f"study{n}"
    project.mkdir()
    (project / ".maneuver").write_text("")
    (project / "compact_1l0_mt.toml").write_text((ROOT / "vehicles" / "compact_1l0_mt.toml").read_text())
    p = project / f"losses_monte_carlo_{n}.mnv"
    p.write_text(STUDY.read_text().replace("n 100", f"n {n}").replace('"../../vehicles/', '"'))
    return p


def monte_carlo(tmp: Path, bare_loop_steps_per_s) -> None:
    for n in [int(x) for x in os.environ.get("MC_DRAWS", "100,1000").split(",")]:
        ref = bare_loop_steps_per_s() / 1e6
        seq = STUDY if n == 100 else study_of(n, tmp)
        wall, batch = regress([str(seq), "--workers", "2", "--run-reports", "failed"], tmp / f"mc{n}")
        cpu = CPU[tmp / f"mc{n}"]
        print(f"| Monte Carlo study, {n} draws | 2 local | {ran(batch)} | {wall:.1f} | {ran(batch) / wall:.1f} samples/s "
              f"| {cpu:.1f} ({ran(batch) / cpu * 2:.1f} samples/s on 2 cores of its own) | {ref:.1f} M steps/s |",
              flush=True)


def main() -> None:
    from realtime import bare_loop_steps_per_s, hot_loop_state  # benchmarks/realtime.py: this machine's speed now

    parts = set(sys.argv[1:]) or {"nightly", "study", "mc", "dask"}
    print(f"hot loop: {hot_loop_state()}")
    print(f"reference: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s\n")
    print("| batch | workers | runs | wall s | throughput | simulated s per wall s |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if "nightly" in parts:
            for w in (1, 2):
                wall, batch = regress(["regress.toml", "--workers", str(w)], tmp / f"n{w}")
                line(f"nightly (regress.toml): {batch['verdict']}", f"{w} local", wall, ran(batch),
                     simulated_s(tmp / f"n{w}", batch))
        if "study" in parts:
            for w, reports in ((1, "failed"), (2, "failed"), (2, "all")):
                wall, batch = regress([str(STUDY), "--workers", str(w), "--run-reports", reports], tmp / f"s{w}{reports}")
                line(f"Monte Carlo study, run reports: {reports}", f"{w} local", wall, ran(batch),
                     simulated_s(tmp / f"s{w}{reports}", batch), "samples")
        if "mc" in parts:
            print("\n| study | workers | samples | wall s | throughput | CPU s, all its processes | reference "
                  "(bare loop) |")
            print("|---|---|---|---|---|---|---|")
            monte_carlo(tmp, bare_loop_steps_per_s)
        if "dask" in parts:
            from distributed import LocalCluster

            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                              silence_logs=40) as cluster:
                addr = cluster.scheduler_address
                wall, batch = regress(["regress.toml", "--cluster", addr], tmp / "d")
                line(f"nightly on Dask: {batch['verdict']}", "2 Dask workers", wall, ran(batch),
                     simulated_s(tmp / "d", batch))
                wall, batch = regress([str(STUDY), "--cluster", addr, "--run-reports", "failed"], tmp / "ds")
                line("Monte Carlo study on Dask", "2 Dask workers", wall, ran(batch), simulated_s(tmp / "ds", batch),
                     "samples")


if __name__ == "__main__":
    main()
