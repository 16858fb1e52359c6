"""The long fuzzing run of every input reader (docs/robustness.md, "Fuzzing"): more than 10,000
grammar-aware inputs (sequences, vehicles, benches, matrices, traces, road profiles) through the
code that reads them, and what each gave.

    python benchmarks/fuzz_inputs.py [PYTEST ARGS]   # nice it: some minutes of one core; e.g. -k traces

It runs `pytest tests/test_fuzz_inputs.py --fuzz-long` (fixed seed: the same inputs every time) and
prints, per kind of input, how many were tried, accepted, refused with a located error, refused
with anything else (foreign) and stopped for running over the per-example limit (hangs).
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
COLUMNS = ("accepted", "clean errors", "foreign", "hangs")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        tally = Path(tmp) / "tally.json"
        env = {**os.environ, "MANEUVER_FUZZ_TALLY": str(tally)}
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--fuzz-long",
                               str(ROOT / "tests" / "test_fuzz_inputs.py"), *sys.argv[1:]], cwd=ROOT, env=env)
        wall = time.perf_counter() - t0
        counts = json.loads(tally.read_text()) if tally.exists() else {}
    print(f"\n{'input':<11}{'tried':>8}" + "".join(f"{c:>14}" for c in COLUMNS))
    total = {c: 0 for c in COLUMNS}
    for kind, c in counts.items():
        n = sum(c.values())
        if not n:
            continue
        print(f"{kind:<11}{n:>8}" + "".join(f"{c.get(k, 0):>14}" for k in COLUMNS))
        for k in COLUMNS:
            total[k] += c.get(k, 0)
    print(f"{'all':<11}{sum(total.values()):>8}" + "".join(f"{total[k]:>14}" for k in COLUMNS))
    print(f"wall time {wall:.0f} s; pytest exit code {proc.returncode}")
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
