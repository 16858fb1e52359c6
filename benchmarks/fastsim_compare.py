"""maneuver against NREL FASTSim 3 on equal 1 ms steps: the ratio of their real-time factors.

    pip install -e '.[compare]'        # FASTSim, at the version this comparison was made with
    python benchmarks/fastsim_compare.py [--rounds N]

FASTSim drives its shipped 2012_Ford_Fusion.yaml over maneuver's own hwfet.csv, resampled to a 1 ms
step by linear interpolation, with trace misses allowed (SimParams.trace_miss_opts = "Allow"; the
default, "Error", stops the run at the first step whose speed falls short of the trace). It is timed
twice: as shipped, keeping its full state history every step (save_interval 1), and with the history
off (save_interval None), its fastest way. Only SimDrive.run() is timed, after one untimed warm-up
run; building the SimDrive (copying vehicle and cycle into the Rust core) is not.

maneuver runs the shipped warm-up (sequences/warmup_hwfet.mnv, two HWFETs) and the same sequence
with one HWFET, both with the control step and the physics step at 1 ms, timed as
benchmarks/realtime.py does: Runner.run() in a fresh process, the recording and event log written
to a temporary folder, load-cell noise on.

The configurations are interleaved, one of each per round, so that the machine's drift (this VM's
speed varies by a factor up to 1.7 over a day) falls on all of them alike; each keeps its best
round. The bare-loop reference of benchmarks/realtime.py is measured before and after. The ratio
is published, not an absolute time: it is maneuver's factor over FASTSim's fastest.

FASTSim's result is checked before any figure is printed: it must have run every step and its
achieved distance must be within 3 % of the cycle's. The steps where its achieved speed fell more
than 0.01 km/h below the trace are counted from its history and printed with the largest shortfall:
at steps under a second the Fusion falls behind HWFET's harder accelerations (about 86 s of the
765 s, by up to 5.4 km/h, 0.2 % of the distance), which it does not at the cycle's own 1 s step.
FASTSim's step is a quasi-static power balance of a backward-facing model (the power the trace
asks for, limited by the powertrain, and the achieved speed solved where it is short); maneuver's is
a closed loop (driver robot, gearbox and shifts, the roller bench's drive loop and its plant, the
load cell's noise, the road-load model, monitors and checks, a 10 Hz recording), with a different
car (the shipped compact). The ratio compares the cost of a 1 ms step of each, not the same model.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from realtime import ROOT, bare_loop_steps_per_s, hot_loop_state, measure  # noqa: E402

STEP_S = 0.001
VEHICLE = "2012_Ford_Fusion.yaml"
WARMUP = ROOT / "sequences" / "warmup_hwfet.mnv"
DISTANCE_TOLERANCE = 0.03  # FASTSim's achieved distance against the cycle's, as a fraction
MISS_KMH = 0.01  # a step whose achieved speed is this far below the trace's counts as a trace miss


def import_fastsim():
    """fastsim, or None where it is not installed."""
    try:
        import fastsim
    except ImportError:
        return None
    return fastsim


def hwfet_at_1ms() -> tuple[np.ndarray, np.ndarray, float]:
    """maneuver's shipped HWFET, linearly interpolated onto a 1 ms grid: time s, speed m/s, distance m."""
    from maneuver import cycles

    trace = cycles.shipped("HWFET")
    n = round(trace.duration_s / STEP_S)
    t = np.arange(n + 1) * STEP_S
    v = np.interp(t, trace.time_s, trace.speed_mps)
    return t, v, float(np.trapezoid(v, t))


class FastSimHwfet:
    """The Fusion on the 1 ms HWFET: a fresh SimDrive per run, only run() timed."""

    def __init__(self, fsim, t: np.ndarray, v: np.ndarray) -> None:
        self.fsim = fsim
        self.cycle = fsim.Cycle.from_dict({"time_seconds": t.tolist(), "speed_meters_per_second": v.tolist()})
        params = fsim.SimParams.default().to_dict()
        params["trace_miss_opts"] = "Allow"
        self.params = fsim.SimParams.from_dict(params)
        self.duration_s = float(t[-1] - t[0])

    def sim_drive(self, history: bool):
        veh = self.fsim.Vehicle.from_resource(VEHICLE)
        veh.set_save_interval(1 if history else None)
        return self.fsim.SimDrive(veh, self.cycle, self.params)

    def rtf(self, history: bool) -> float:
        sd = self.sim_drive(history)
        t0 = time.perf_counter()
        sd.run()
        return self.duration_s / (time.perf_counter() - t0)

    def outcome(self, v_cycle: np.ndarray) -> dict:
        """One run with history: achieved distance, the steps off the trace and the largest shortfall.

        Its own per-step flag (history cyc_met) stays true in Allow mode; cyc_met_overall turns false
        at the first miss. So the misses are counted here from the achieved speed."""
        sd = self.sim_drive(history=True)
        sd.run()
        veh = sd.to_dict()["veh"]
        hist = veh["history"]
        shortfall_mps = v_cycle[:len(hist["i"])] - np.asarray(hist["speed_ach_meters_per_second"])
        missed = shortfall_mps > MISS_KMH / 3.6
        overall = np.asarray(hist["cyc_met_overall"], dtype=bool)
        return {"distance_m": float(veh["state"]["dist_meters"]), "steps": len(shortfall_mps),
                "missed_steps": int(missed.sum()), "max_shortfall_kmh": float(shortfall_mps.max()) * 3.6,
                "first_miss_s": float(hist["time_seconds"][np.argmin(overall)]) if not overall.all() else None}


def single_hwfet_sequence(folder: Path) -> Path:
    """The shipped warm-up with one HWFET instead of two (its vehicle path made absolute)."""
    text = WARMUP.read_text(encoding="utf-8")
    for old, new in (("drive cycle HWFET repeat 2", "drive cycle HWFET"),
                     ('vehicle "../vehicles/', f'vehicle "{ROOT}/vehicles/')):
        if old not in text:
            raise SystemExit(f"{WARMUP}: no '{old}' to derive the single-HWFET sequence from")
        text = text.replace(old, new)
    path = folder / "hwfet_once.mnv"
    path.write_text(text, encoding="utf-8")
    return path


def check_fastsim(out: dict, distance_m: float, n_steps: int) -> None:
    """Stop with a clear message (exit 1) unless FASTSim drove the whole cycle."""
    off = out["distance_m"] / distance_m - 1.0
    if out["steps"] != n_steps or abs(off) > DISTANCE_TOLERANCE:
        raise SystemExit(f"FASTSim's run is not sane: {out['distance_m']:.1f} m driven against the cycle's "
                         f"{distance_m:.1f} m ({off:+.1%}) in {out['steps']} steps; no figure printed")


def run_rounds(fs: FastSimHwfet, single: Path, rounds: int) -> dict[str, list[dict]]:
    """Each configuration once per round, in alternation."""
    runs: dict[str, list[dict]] = {k: [] for k in ("fs_hist", "fs_bare", "mnv_warmup", "mnv_hwfet")}
    for r in range(rounds):
        runs["fs_hist"].append({"rtf": fs.rtf(history=True), "sim_s": fs.duration_s})
        runs["fs_bare"].append({"rtf": fs.rtf(history=False), "sim_s": fs.duration_s})
        runs["mnv_warmup"].append(measure(WARMUP, STEP_S, STEP_S, 1))
        runs["mnv_hwfet"].append(measure(single, STEP_S, STEP_S, 1))
        print(f"  round {r + 1}/{rounds}: " + ", ".join(f"{k} {v[-1]['rtf']:.0f}x" for k, v in runs.items()),
              flush=True)
    return runs


def print_table(runs: dict[str, list[dict]]) -> None:
    best = {k: max(v, key=lambda x: x["rtf"]) for k, v in runs.items()}
    peer = max(best["fs_hist"]["rtf"], best["fs_bare"]["rtf"])
    rows = [("FASTSim, 2012 Fusion, HWFET, history every step", "fs_hist", "-"),
            ("FASTSim, 2012 Fusion, HWFET, no history", "fs_bare", "-"),
            ("maneuver, warm-up (2 x HWFET)", "mnv_warmup", None),
            ("maneuver, 1 x HWFET", "mnv_hwfet", None)]
    print(f"\n| run (1 ms steps) | sim s | x real time, best of {len(runs['fs_hist'])} | over FASTSim's best | verdict |")
    print("|---|---|---|---|---|")
    for label, key, verdict in rows:
        b = best[key]
        print(f"| {label} | {b['sim_s']:.1f} | {b['rtf']:.0f} | {b['rtf'] / peer:.2f} | "
              f"{verdict or b['verdict']} |")
    per_round = [w["rtf"] / max(h["rtf"], n["rtf"])
                 for w, h, n in zip(runs["mnv_warmup"], runs["fs_hist"], runs["fs_bare"])]
    print(f"\nwarm-up over FASTSim's best, round by round: {', '.join(f'{r:.2f}' for r in per_round)}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="rounds of all four configurations; each keeps its best")
    args = ap.parse_args()
    fsim = import_fastsim()
    if fsim is None:
        print("fastsim is not installed: pip install -e '.[compare]' (from the repository's root)", file=sys.stderr)
        return 2
    print(f"FASTSim {importlib.metadata.version('fastsim')}, maneuver {importlib.metadata.version('maneuver')}; "
          f"hot loop: {hot_loop_state()}")
    print(f"reference before: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")
    t, v, distance_m = hwfet_at_1ms()
    fs = FastSimHwfet(fsim, t, v)
    out = fs.outcome(v)  # also FASTSim's warm-up run
    check_fastsim(out, distance_m, len(t))
    first = f"from t = {out['first_miss_s']:.3f} s" if out["first_miss_s"] is not None else "never"
    print(f"FASTSim on HWFET at 1 ms: {out['steps']} steps, {out['distance_m']:.1f} m driven of the cycle's "
          f"{distance_m:.1f} m ({out['distance_m'] / distance_m - 1:+.2%}); {out['missed_steps']} steps "
          f"({out['missed_steps'] * STEP_S:.1f} s) more than {MISS_KMH} km/h below the trace, by at most "
          f"{out['max_shortfall_kmh']:.2f} km/h; its cyc_met_overall false {first}")
    with tempfile.TemporaryDirectory() as d:
        runs = run_rounds(fs, single_hwfet_sequence(Path(d)), args.rounds)
    print_table(runs)
    print(f"reference after: a bare Python 1-D vehicle loop does {bare_loop_steps_per_s() / 1e6:.1f} M steps/s")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except subprocess.CalledProcessError as e:  # a maneuver run failed: its own message
        print(f"fastsim_compare: a maneuver run failed:\n{e.stderr.strip()}", file=sys.stderr)
        sys.exit(1)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # FASTSim's errors, and a Rust panic (pyo3's PanicException is a BaseException)
        first = str(e).splitlines()[0] if str(e) else ""
        print(f"fastsim_compare: {type(e).__name__}: {first}", file=sys.stderr)
        sys.exit(1)
