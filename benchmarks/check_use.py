"""What `use` costs `maneuver check`: the three sequences of the worked example (docs/language.md,
"A worked example") checked as shipped and on the shared procedures of sequences/library/.

    python benchmarks/check_use.py [--repeat N]

In process, after a first check (the parser's tables built, the vehicle and bench files in the OS's
cache): the median of N checks of each file. Start-up (the imports) is the same for both and is
measured by benchmarks/ of the speed work, not here.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from maneuver.plan import check_sequence

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("coastdown", "road_load_setting", "road_load_setting_van")


def median_ms(path: Path, repeat: int) -> float:
    check_sequence(path)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        check_sequence(path)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args()
    print(f"{'sequence':<24} {'as shipped':>11} {'on library':>11}")
    for name in NAMES:
        own = median_ms(ROOT / "sequences" / f"{name}.mnv", args.repeat)
        shared = median_ms(ROOT / "sequences" / "library" / f"{name}.mnv", args.repeat)
        print(f"{name:<24} {own:>8.1f} ms {shared:>8.1f} ms")


if __name__ == "__main__":
    main()
