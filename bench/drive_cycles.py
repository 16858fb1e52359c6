"""How well the driver robot drives every shipped cycle with every drivable shipped vehicle.

    python bench/drive_cycles.py [--step 0.01] [--noise]

One run per vehicle and cycle on the virtual bench; prints the SAE J2951 indices, the EPA and WLTP
window violations and the real-time factor. docs/performance.md quotes its output.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from maneuver import cycles
from maneuver.dsl.parser import parse
from maneuver.model.check import check_model
from maneuver.params.vehicle import load_vehicle
from maneuver.scheduler.runner import RunOptions, Runner

ROOT = Path(__file__).resolve().parent.parent
CYCLES = ["HWFET", "UDDS", "WLTC3b", "US06", "NEDC"]


def drive(vehicle: Path, cycle: str, step: float, noise: bool) -> dict:
    text = f'vehicle "{vehicle}"\nstep drive:\n    shift auto\n    drive cycle {cycle}\n'
    plan = check_model(parse(text, ROOT / "bench" / "cycle.mnv"), timestep_s=step)
    runner = Runner(plan, RunOptions(noise=noise))
    t0 = time.perf_counter()
    res = runner.run()
    wall = time.perf_counter() - t0
    table = res.steps[0].traces[0]
    return {"verdict": res.verdict, "rtf": res.duration_s / wall, **table["j2951"],
            "epa": table["windows"]["epa"]["violations"], "wltp": table["windows"]["wltp"]["violations"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--step", type=float, default=0.01)
    ap.add_argument("--noise", action="store_true")
    args = ap.parse_args()
    vehicles = [p for p in sorted((ROOT / "vehicles").glob("*.toml")) if load_vehicle(p).drivable
                and (load_vehicle(p).physical is None or load_vehicle(p).physical.driven_axle != "both")]
    print(f"step {args.step * 1000:g} ms, load-cell noise {'on' if args.noise else 'off'}")
    print(f"| vehicle | cycle | RMSSE km/h | IWR % | ER % | DR % | ASCR % | EPA viol. | WLTP viol. | x real time |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for v in vehicles:
        for c in CYCLES:
            r = drive(v, c, args.step, args.noise)
            print(f"| {v.stem} | {c} | {r['rmsse_kmh']:.3f} | {r['iwr_pct']:+.2f} | {r['er_pct']:+.2f} | "
                  f"{r['dr_pct']:+.2f} | {r['ascr_pct']:+.2f} | {r['epa']} | {r['wltp']} | {r['rtf']:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
