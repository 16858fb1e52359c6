"""Every shipped sequence's three output files, pinned by their SHA-256.

A refactor proves itself by giving the same bytes as before (DEVELOPERS.md): each shipped sequence
(and the first and last run of each shipped study) runs at its own steps and at a 1 ms physics step,
and result.json, recording.csv and events.jsonl are hashed. tests/test_golden_outputs.py compares the
hashes with tests/data/golden_outputs.json.

    python tests/golden_outputs.py            # compare, and say which files differ
    python tests/golden_outputs.py --update   # pin the present bytes (only for a change that means to
                                              # change outputs: say why in the commit)
    python tests/golden_outputs.py --keep DIR # also keep the files, to diff against another checkout

Paths are given relative to the repository (the outputs name them), so a clone elsewhere gives the
same bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PINNED = ROOT / "tests" / "data" / "golden_outputs.json"
OUTPUTS = ("result.json", "recording.csv", "events.jsonl")
MODES = {"own": {}, "physics_1ms": {"physics_step_s": 0.001}}


def cases() -> list[tuple[str, str, dict, dict | None]]:
    """(case id, sequence path relative to the repository, step settings, study variation)."""
    from maneuver.dsl.parser import parse_file
    from maneuver.plan.variation import expand

    out = []
    for seq in sorted((ROOT / "sequences").rglob("*.mnv")):
        rel = seq.relative_to(ROOT).as_posix()
        if rel.startswith("sequences/library/"):
            continue  # the worked example of shared procedures: tests/test_library.py holds it to the originals' bytes
        variations = parse_file(seq).variations
        sets = [None] if not variations else [expand(variations)[0], expand(variations)[-1]]
        for mode, steps in MODES.items():
            for ps in sets:
                suffix = "" if ps is None else f"@{ps.index:04d}"
                out.append((f"{rel}{suffix}:{mode}", rel, steps, None if ps is None else ps.as_dict()))
    return out


def run_case(rel: str, steps: dict, variation: dict | None, out: Path) -> dict[str, str]:
    """Run one case into `out` as `maneuver run` does (load-cell noise on); -> file name -> sha256."""
    from maneuver.plan import check_sequence
    from maneuver.scheduler.runner import RunOptions
    from maneuver.session import run_plan

    plan = check_sequence(rel, variation=variation, **steps)
    run_plan(plan, out, RunOptions(noise=True))  # result.json included
    return {name: hashlib.sha256((out / name).read_bytes()).hexdigest() for name in OUTPUTS}


def measure(keep: Path | None = None) -> dict[str, dict[str, str]]:
    cwd = os.getcwd()
    os.chdir(ROOT)  # the outputs name the sequence and vehicle paths as given: relative ones
    try:
        hashes = {}
        with tempfile.TemporaryDirectory(prefix="maneuver-golden-") as tmp:
            for case, rel, steps, variation in cases():
                folder = (keep or Path(tmp)) / case.replace("/", "_").replace(":", "__").replace("@", "_")
                hashes[case] = run_case(rel, steps, variation, folder)
        return hashes
    finally:
        os.chdir(cwd)


def differences(pinned: dict, now: dict) -> list[str]:
    out = []
    for case in sorted(set(pinned) | set(now)):
        if case not in now:
            out.append(f"{case}: pinned, but no longer a case")
        elif case not in pinned:
            out.append(f"{case}: a new case, not pinned")
        else:
            out += [f"{case}: {name} differs" for name in OUTPUTS if pinned[case].get(name) != now[case][name]]
    return out


def main(argv: list[str]) -> int:
    keep = Path(argv[argv.index("--keep") + 1]).resolve() if "--keep" in argv else None
    now = measure(keep)
    if "--update" in argv:
        PINNED.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"pinned {len(now)} cases in {PINNED.relative_to(ROOT)}")
        return 0
    diff = differences(json.loads(PINNED.read_text(encoding="utf-8")), now)
    print("\n".join(diff) if diff else f"all {len(now)} cases give the pinned bytes")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    sys.exit(main(sys.argv[1:]))
