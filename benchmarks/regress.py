"""Batch throughput: the shipped nightly batch and a Monte Carlo study, on 1 and 2 local workers and
on a Dask cluster of 2 worker processes on this machine (docs/performance.md, "Batches").

    python benchmarks/regress.py [nightly] [study] [dask]      # default: all three

Each batch runs through `maneuver regress` into a temporary folder; the wall time is the command's
own (start-up, checking, running, merging), and runs per hour count the runs that ran.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "sequences" / "studies" / "losses_monte_carlo.mnv"


def regress(args: list[str], out: Path) -> tuple[float, dict]:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "maneuver", "regress", *args, "--out", str(out), "--quiet", "--no-db"],
                   cwd=ROOT, check=False, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "batch.json").read_text())


def ran(batch: dict) -> int:
    return sum(r["verdict"] not in ("not applicable",) and r["folder"] is not None for r in batch["runs"])


def simulated_s(out: Path, batch: dict) -> float:
    return sum(json.loads((out / r["folder"] / "result.json").read_text())["duration_s"]
               for r in batch["runs"] if r["folder"])


def line(what: str, workers: str, wall: float, n: int, sim: float, unit: str = "runs") -> None:
    print(f"| {what} | {workers} | {n} | {wall:.1f} | {n / wall * 3600:.0f} {unit}/h ({n / wall:.2f}/s) | "
          f"{sim / wall:.0f} |", flush=True)


def main() -> None:
    from realtime import bare_loop_steps_per_s, hot_loop_state  # benchmarks/realtime.py: this machine's speed now

    parts = set(sys.argv[1:]) or {"nightly", "study", "dask"}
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
