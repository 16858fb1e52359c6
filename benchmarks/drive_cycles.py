"""How well the driver robot drives every shipped cycle with every drivable shipped vehicle.

    python benchmarks/drive_cycles.py [--step 0.01] [--noise] [--vehicle STEM ...]

One run per vehicle and cycle on the virtual bench it stands on (an all-wheel-drive car on the 4x4
bench, whose per-wheel road is simulated in physical form); prints the SAE J2951 indices, the EPA
and WLTP window violations and the real-time factor. `--vehicle awd_suv_ev` runs that vehicle's rows
only. docs/performance.md quotes its output.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from maneuver import cycles
from maneuver.dsl.parser import parse
from maneuver.plan import check_model
from maneuver.params.vehicle import load_vehicle
from maneuver.scheduler.runner import RunOptions, Runner

ROOT = Path(__file__).resolve().parent.parent
CYCLES = ["HWFET", "UDDS", "WLTC3b", "US06", "NEDC"]


def bench_header(vehicle: Path) -> str:
    """The header lines that put the vehicle on a bench it can stand on."""
    ph = load_vehicle(vehicle).physical
    return "road load physical\nbench awd_4x4\n" if ph is not None and ph.driven_axle == "both" else ""


def drive(vehicle: Path, cycle: str, step: float, noise: bool) -> dict:
    text = f'vehicle "{vehicle}"\n{bench_header(vehicle)}step drive:\n    shift auto\n    drive cycle {cycle}\n'
    plan = check_model(parse(text, ROOT / "benchmarks" / "cycle.mnv"), timestep_s=step)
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
    ap.add_argument("--vehicle", nargs="+", metavar="STEM", help="only these vehicles (file names without .toml)")
    args = ap.parse_args()
    vehicles = [p for p in sorted((ROOT / "vehicles").glob("*.toml")) if load_vehicle(p).drivable
                and (args.vehicle is None or p.stem in args.vehicle)]
    if args.vehicle and len(vehicles) != len(set(args.vehicle)):
        ap.error(f"unknown or undrivable vehicle among {args.vehicle}")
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
