"""Baselines: the key figures of an accepted batch, and the drift of a new batch from them.

baseline.json holds, per run id, the figures of regress/figures.py. A drift is a figure outside
its tolerance (numbers), a changed verdict (text), or a figure one side has and the other lacks.
Runs the baseline does not know are new, not drifts; runs of the baseline that this batch did
not run (a --rerun-failed batch runs a few) are not compared.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

from maneuver.errors import ManeuverError
from maneuver.regress.figures import METADATA
from maneuver.regress.matrix import Tolerance

SCHEMA = "maneuver.baseline/1"


class BaselineError(ManeuverError):
    pass


def read_record(folder: Path, name: str, schema: str, missing: str) -> dict:
    """A batch's own JSON file (baseline.json, batch.json), or a clear error: absent, unreadable,
    or of another kind."""
    path = folder / name
    if not path.is_file():
        raise BaselineError(f"{folder} holds no {name}: {missing}")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise BaselineError(f"cannot read {path}: {e}") from None
    if not isinstance(data, dict) or data.get("schema") != schema:
        found = data.get("schema") if isinstance(data, dict) else None
        raise BaselineError(f"{path} is not a maneuver {name} (schema {found!r}, expected {schema})")
    return data


def load_baseline(folder: Path) -> dict[str, dict]:
    return read_record(folder, "baseline.json", SCHEMA, "write one with --update-baseline")["runs"]


def write_baseline(folder: Path, runs: dict[str, dict]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "baseline.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"schema": SCHEMA, "runs": dict(sorted(runs.items()))}, indent=1) + "\n",
                   encoding="utf-8")
    tmp.replace(path)
    return path


def drifts(old: dict, new: dict, tolerance: Callable[[str], Tolerance]) -> list[dict]:
    """Every figure of one run that left its baseline; run metadata (`duration_s`) never drifts. A
    number's drift says its change in absolute and relative terms (`change`, `change_pct`)."""
    out = []
    for name in list(old) + [k for k in new if k not in old]:
        if name in METADATA:
            continue
        a, b = old.get(name), new.get(name)
        if name not in old or name not in new:
            out.append({"figure": name, "old": a, "new": b, "tolerance": "present in both",
                        "why": "missing in this batch" if b is None else "not in the baseline"})
        elif a is None or b is None or isinstance(a, str) or isinstance(b, str):  # text, or no value
            if a != b:
                out.append({"figure": name, "old": a, "new": b, "tolerance": "equal", "why": "changed"})
        else:
            tol = tolerance(name)
            if not tol.allows(float(a), float(b)):
                out.append({"figure": name, "old": a, "new": b, "tolerance": tol.text(),
                            "why": f"drifted by {b - a:+.6g}"
                                   + (f" ({(b - a) / abs(a) * 100:+.3g} %)" if a else ""),
                            "change": round(b - a, 9), "change_pct": round((b - a) / abs(a) * 100, 6) if a else None})
    return out


def compare(baseline: dict[str, dict], runs: dict[str, dict], tolerance: Callable[[str], Tolerance]) -> dict:
    """{run id: [drift, ...]} for the runs both know; and the runs the baseline lacks."""
    result = {"drifts": {}, "new_runs": sorted(set(runs) - set(baseline)),
              "compared": sorted(set(runs) & set(baseline))}
    for rid in result["compared"]:
        d = drifts(baseline[rid], runs[rid], tolerance)
        if d:
            result["drifts"][rid] = d
    return result
