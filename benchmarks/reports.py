"""What writing report.html costs (docs/performance.md, docs/reports.md).

    python benchmarks/reports.py [--runs DIR] [--repeat 5] [--before REV] [--no-long] [--renderers]

For runs/coastdown and runs/warmup_hwfet (made in a temporary folder when `--runs DIR` does not
hold them), the median of `--repeat` writes of report.html:
- in the process, with numpy already imported, as `maneuver run` writes it after a run;
- in a fresh Python process, imports included, as `maneuver report DIR` writes it;
and the page's size. `--before REV` times the report.html of a git revision (for example `383508e`,
the last before the uPlot report: its src/maneuver/report/html.py, loaded from git) on the same folders.
Unless `--no-long`, a 2.1-hour run (HWFET x10, made here) shows that the page stays small
whatever the run's length. `--renderers` times the alternatives the report's renderer was chosen
against: matplotlib's import and three decimated 3000-point PNG plots.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LONG = """sequence "HWFET x10, 2.1 h"
vehicle "{vehicle}"
step drive:
    shift auto
    drive cycle HWFET repeat 10
    check trace within epa window
    check rmsse < 0.8 km/h
"""


def make_run(out: Path, seq: Path) -> Path:
    from maneuver.plan import check_sequence
    from maneuver.scheduler.runner import RunOptions
    from maneuver.session import run_plan

    if not (out / "result.json").is_file():
        run_plan(check_sequence(seq), out, RunOptions())
    return out


def in_process(html_report, run: Path, repeat: int) -> tuple[float, int]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        page = html_report(run)
        (run / "report.html").write_text(page, encoding="utf-8")
        times.append(time.perf_counter() - t0)
    return statistics.median(times), len(page.encode())


def fresh_process(run: Path, repeat: int) -> float:
    code = ("import time; t0 = time.perf_counter(); from pathlib import Path; "
            "from maneuver.report.html import html_report; "
            f"p = Path({str(run)!r}); (p / 'report.html').write_text(html_report(p), encoding='utf-8'); "
            "print(time.perf_counter() - t0)")
    return statistics.median(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                                  check=True).stdout) for _ in range(repeat))


def html_of_revision(rev: str):
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:src/maneuver/report/html.py"], capture_output=True,
                         text=True, check=True).stdout
    path = Path(tempfile.mkdtemp()) / "html_before.py"
    path.write_text(src, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("html_before", path)
    mod = importlib.util.module_from_spec(spec)
    t0 = time.perf_counter()
    spec.loader.exec_module(mod)
    import matplotlib.pyplot  # noqa: F401  (the old report imports it on its first call: counted here)

    return mod.html_report, time.perf_counter() - t0


def renderers() -> None:
    t0 = time.perf_counter()
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    t1 = time.perf_counter()
    x = np.linspace(0, 1500, 3000)
    for _ in range(3):
        fig, ax = plt.subplots(figsize=(11, 3.4))
        ax.fill_between(x, np.sin(x / 30) * 40 + 45, np.sin(x / 30) * 40 + 52, alpha=0.3)
        ax.plot(x, np.sin(x / 30) * 40 + 48)
        ax.plot(x, np.sin(x / 30) * 40 + 48.5)
        fig.tight_layout()
        fig.savefig(io.BytesIO(), format="png", dpi=90)
        plt.close(fig)
    t2 = time.perf_counter()
    print(f"matplotlib: import {t1 - t0:.3f} s, three decimated 3000-point PNG plots {t2 - t1:.3f} s "
          f"({(t2 - t1) / 3:.3f} s each)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, help="a folder with coastdown/ and warmup_hwfet/ run folders")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--before", metavar="REV", help="also time the report.html of this git revision")
    ap.add_argument("--no-long", action="store_true", help="skip the 2.1-hour run")
    ap.add_argument("--renderers", action="store_true", help="time matplotlib as a renderer too")
    ap.add_argument("--renderers-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.renderers_only:
        return renderers()
    tmp = Path(tempfile.mkdtemp(prefix="reports_bench_"))
    base = args.runs or tmp
    runs = {name: make_run(base / name, ROOT / "sequences" / f"{name}.mnv") for name in ("coastdown", "warmup_hwfet")}
    if not args.no_long:
        (tmp / "long.mnv").write_text(LONG.format(vehicle=ROOT / "vehicles" / "compact_1l0_mt.toml"))
        runs["hwfet_x10 (2.1 h)"] = make_run(tmp / "long", tmp / "long.mnv")
    from maneuver.report.html import html_report

    for name, run in runs.items():
        rows = sum(1 for _ in (run / "recording.csv").open()) - 1
        t, size = in_process(html_report, run, args.repeat)
        fresh = fresh_process(run, args.repeat)
        print(f"{name}: report.html {size / 1024:.0f} KiB from {rows} recorded rows; written in {t:.3f} s in the "
              f"process (median of {args.repeat}), {fresh:.3f} s in a fresh process with its imports")
    if args.before:
        old, imports = html_of_revision(args.before)
        for name in ("coastdown", "warmup_hwfet"):
            t, size = in_process(old, runs[name], args.repeat)
            print(f"{name} at {args.before}: report.html {size / 1024:.0f} KiB written in {t:.3f} s in the process "
                  f"(median of {args.repeat}; its matplotlib import, once, {imports:.3f} s more)")
        for run in runs.values():
            (run / "report.html").write_text(html_report(run), encoding="utf-8")
    if args.renderers:  # in a fresh process: its own import of matplotlib counts
        subprocess.run([sys.executable, __file__, "--renderers-only"], check=True)


if __name__ == "__main__":
    main()
