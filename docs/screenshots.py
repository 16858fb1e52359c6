"""The screenshots in docs/reports.md and docs/regression.md, made again:

    python docs/screenshots.py

- images/tui_warmup.svg: the live dashboard 900 s into sequences/warmup_hwfet.mnv, rendered by
  rich's own SVG export of a terminal;
- the pages, taken in headless Chromium by the tests that open them and check them
  (tests/test_report_html.py, run here with MANEUVER_DOCS_IMAGES=docs/images):
  images/report_coastdown.png (the answer and the key figures of sequences/coastdown.mnv),
  images/report_warmup.png (the warm-up's two HWFETs, EPA window, every J2951 rating),
  images/report_udds.png (a UDDS judged by the EPA window only), images/report_failed.png (the
  failures of a coastdown judged at 0.02 %, with a statement that times out), images/report_energy.png
  (where the coastdown's energy went) and
  images/index_morning.png (the morning index of the second of three recorded nights: new
  failures, the changed files beside them, a drift named by its check, the trends).

The tests drive Chromium (Debian's package) through tests/headless.py, the DevTools client, and
check that no JavaScript error occurred and that the key figures and the failures are on the page.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from rich.console import Console

from maneuver.plan import check_sequence
from maneuver.report.reports import write_reports
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
from maneuver.tui import Dashboard

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))
from headless import find_chromium  # noqa: E402


def tui_svg(out: Path) -> Path:
    plan = check_sequence(ROOT / "sequences" / "warmup_hwfet.mnv")
    board = Dashboard(plan.sequence.name, plan.bench.name)
    shot: dict[str, str] = {}

    def observe(snap):
        board.observe(snap)
        if snap.t_s >= 900.0 and "svg" not in shot:
            console = Console(record=True, width=110, file=open("/dev/null", "w"), force_terminal=True)
            console.print(board)
            shot["svg"] = console.export_svg(title="maneuver run sequences/warmup_hwfet.mnv")

    run_plan(plan, out, RunOptions(publish_every_s=0.5), observer=observe)
    write_reports(out, ("report.html", "junit.xml"))
    (HERE / "images" / "tui_warmup.svg").write_text(shot["svg"], encoding="utf-8")
    return out


def main() -> None:
    import os
    import subprocess

    (HERE / "images").mkdir(exist_ok=True)
    if find_chromium() is None:
        raise SystemExit("no chromium: apt-get install chromium")
    with tempfile.TemporaryDirectory() as d:
        tui_svg(Path(d) / "warmup")
    env = dict(os.environ, MANEUVER_DOCS_IMAGES=str(HERE / "images"))
    tests = ["tests/test_report_html.py", "-k", "chromium", "-q"]
    subprocess.run([sys.executable, "-m", "pytest", *tests], cwd=ROOT, env=env, check=True)
    print("docs/images/tui_warmup.svg, report_coastdown.png, report_warmup.png, report_udds.png, "
          "report_failed.png, report_energy.png, index_morning.png")


if __name__ == "__main__":
    main()
