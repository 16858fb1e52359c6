"""How much the SAE J2951 indices depend on where the standstill mask comes from.

    python benchmarks/j2951_mask.py [--lag 2.5] [--vehicle STEM] [--sequence FILE ...]

EPA's REVS_SAEJ2951.m zeroes both traces where the *driven* speed is at or below 0.03 m/s after
smoothing (maneuver's default, `zero_mask="driven"`); zeroing each trace by its own speed
(`zero_mask="each"`) differs wherever one trace stands while the other moves. Here each shipped
cycle is "driven" by a driver who follows it `--lag` seconds late (the target delayed, held at its
first value), and both forms are computed on the same pair of traces. `--sequence` runs shipped
sequences (load-cell noise on) and computes both forms on each drive cycle's recorded speeds, the
driver robot's. docs/physics.md TR-3 quotes the output.
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
from pathlib import Path

import numpy as np

from maneuver import cycles
from maneuver.analysis import trace as tr
from maneuver.params.vehicle import load_vehicle
from maneuver.plan import check_sequence
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

ROOT = Path(__file__).resolve().parent.parent
CYCLES = ["HWFET", "UDDS", "WLTC3b", "US06", "NEDC"]


def lagged_pair(name: str, lag_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The cycle at 10 Hz and the same speeds `lag_s` later: a driver who follows it late."""
    c = cycles.shipped(name)
    t = np.arange(0.0, c.duration_s + 1e-9, tr.STEP_S)
    target = np.interp(t, c.time_s - c.time_s[0], c.speed_mps)
    driven = np.interp(t - lag_s, c.time_s - c.time_s[0], c.speed_mps)
    return target, driven


def recorded_cycles(path: Path):
    """-> (label, target, driven, vehicle) of each drive cycle of a run, from its recording.csv."""
    plan = check_sequence(path)
    with tempfile.TemporaryDirectory() as d:
        run_plan(plan, Path(d), RunOptions(noise=True))
        result = json.loads((Path(d) / "result.json").read_text())
        with open(Path(d) / "recording.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    t = np.array([float(r["time_s"]) for r in rows])
    v = np.array([float(r["speed_kmh"]) for r in rows]) / 3.6
    vt = np.array([float(r["target_speed_kmh"]) for r in rows]) / 3.6
    for step in result["steps"]:
        for tr_ in step.get("traces", []):
            keep = (t >= tr_["start_s"] - 1e-6) & (t <= tr_["start_s"] + tr_["duration_s"] + 1e-6)
            yield tr_["statement"], vt[keep], v[keep], plan.vehicle


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lag", type=float, default=2.5, help="the driver's lag behind the trace, s")
    ap.add_argument("--vehicle", default="compact_1l0_mt", help="a shipped vehicle's stem (road load, test mass)")
    ap.add_argument("--sequence", nargs="*", default=[], help="shipped sequences whose drive cycles to compare")
    a = ap.parse_args()
    veh = load_vehicle(ROOT / "vehicles" / f"{a.vehicle}.toml")
    rl, etw = veh.road_load.coefficients().si(), veh.mass.test_mass_kg
    print(f"{a.vehicle}, driven {a.lag:g} s behind each cycle: EPA's mask (the driven speed's) and each trace's own")
    print("| cycle | DR, EPA's mask | DR, each its own | ER, EPA's | ER, each its own | EER, EPA's | "
          "EER, each its own | RMSSE EPA's - own |")
    print("|---|---|---|---|---|---|---|---|")
    for name in CYCLES:
        target, driven = lagged_pair(name, a.lag)
        epa = tr.j2951(target, driven, rl, etw).as_dict()
        own = tr.j2951(target, driven, rl, etw, zero_mask="each").as_dict()
        cols = [f"{x[k]:.3f} %" for k in ("dr_pct", "er_pct", "eer_pct") for x in (epa, own)]
        print(f"| {name} | " + " | ".join(cols) + f" | {epa['rmsse_kmh'] - own['rmsse_kmh']:+.3f} km/h |")
    if a.sequence:
        print("\n| sequence, cycle | DR EPA's - own | ER EPA's - own | EER EPA's - own | RMSSE EPA's - own |")
        print("|---|---|---|---|---|")
    for seq in a.sequence:
        for label, target, driven, v in recorded_cycles(Path(seq)):
            rl, m = v.road_load.coefficients().si(), v.mass.test_mass_kg
            epa = tr.j2951(target, driven, rl, m).as_dict()
            own = tr.j2951(target, driven, rl, m, zero_mask="each").as_dict()
            d = {k: epa[k] - own[k] for k in ("dr_pct", "er_pct", "eer_pct", "rmsse_kmh")}
            print(f"| {Path(seq).name}, {label} | {d['dr_pct']:+.4f} | {d['er_pct']:+.4f} | {d['eer_pct']:+.4f} | "
                  f"{d['rmsse_kmh']:+.4f} km/h |")

if __name__ == "__main__":
    main()
