"""result.json: the one record of a run that every report is written from (docs/results.md).

No wall-clock time and no host names go in, so the same inputs and seed give the same bytes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from maneuver import __version__
from maneuver.errors import ManeuverError
from maneuver.record.results import RunResult

SCHEMA = "maneuver.result/1"


def result_dict(res: RunResult) -> dict:
    plan = res.plan
    veh = plan.vehicle
    seq = plan.sequence
    return {
        "schema": SCHEMA,
        "maneuver_version": __version__,
        "sequence": {"path": seq.path, "name": seq.name},
        "vehicle": None if veh is None else {  # None: unloaded rollers ('vehicle none')
            "path": plan.vehicle_path,
            "name": veh.name,
            "test_mass_kg": veh.mass.test_mass_kg,
            "effective_mass_kg": round(veh.effective_mass_kg, 6),
            "target": veh.road_load.coefficients().as_dict(),
            "dyno_set": veh.dyno_set().as_dict(),
        },
        "bench": {"ref": plan.bench_ref, "name": plan.bench.name, "kind": plan.bench.kind,
                  "layout": plan.bench.layout},
        "settings": {"timestep_s": plan.timestep_s, "physics_step_s": plan.physics_step_s,
                     "road_load": plan.road_load,
                     "control": plan.control,
                     "calibration": plan.calibration_path,
                     "record_hz": plan.record_hz,
                     "record_hz_actual": round(1.0 / (max(1, round(1.0 / (plan.record_hz * plan.timestep_s)))
                                                      * plan.timestep_s), 6),
                     "seed": plan.seed,
                     "load_cell_noise": res.noise,
                     "variation": plan.variation or None},  # a study's run: its varied vehicle parameters
        "verdict": res.verdict,
        "reason": res.reason,
        **({"operator": list(res.operator)} if res.operator else {}),  # a run the operator touched says so
        "bench_state": {  # what the bench is left with: the dyno setting and the loss calibration
            "dyno_set": None if res.dyno_set is None else res.dyno_set.as_dict(6),
            "calibration": None if res.calibration is None else res.calibration.as_dict(6),
        },
        "duration_s": round(res.duration_s, 6),
        "steps": [
            {
                "name": s.name,
                "verdict": s.verdict,
                "start_s": None if s.start_s is None else round(s.start_s, 6),
                "end_s": None if s.end_s is None else round(s.end_s, 6),
                "message": s.message,
                "criteria": [c.as_dict() for c in s.criteria],
                "coastdowns": s.coastdowns,
                "statistics": s.statistics,
                "traces": s.traces,
                "shifts": s.shifts,
                "procedures": s.procedures,
                **_calls(seq, s.name),
                **({"energy": s.energy} if s.energy is not None else {}),
            }
            for s in res.steps
        ],
        **({"energy": res.energy} if res.energy is not None else {}),
        "monitors": [
            {"condition": mon.text, "reaction": mon.reaction, "line": mon.line,
             "triggered": mon.triggered, "first_time_s": mon.first_time_s}
            for mon in res.monitors
        ],
        "timing": res.timing or {"paced": False},
        "bus": res.frames,
        "files": {"recording": "recording.csv", "events": "events.jsonl", "recording_rows": res.recording_rows,
                  **({"not_written": list(res.not_written)} if res.not_written else {})},
    }


def _calls(seq, step: str) -> dict:
    """The procedures a step calls, with the lines of the calls (only for a step that calls one)."""
    found = next((st for st in seq.steps if st.name == step), None)
    if found is None or not found.calls:
        return {}
    return {"calls": [{"procedure": name, "line": line} for name, line in found.calls]}


def write_result(res: RunResult, out_dir: Path) -> Path:
    """result.json, atomically: whole in a temporary file, flushed to the disk, then renamed over the
    old name, so that it is either the complete new record or not there. A write that fails says so
    and leaves no temporary file."""
    path = out_dir / "result.json"
    tmp = path.with_suffix(".json.tmp")
    data = (json.dumps(result_dict(res), indent=2, sort_keys=False) + "\n").encode("utf-8")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        tmp.replace(path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ManeuverError(f"{path}: cannot write the run's result: {e.strerror or e}") from None
    return path

