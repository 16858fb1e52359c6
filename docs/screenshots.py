"""The screenshots in docs/reports.md, made again:

    python docs/screenshots.py

- images/tui_warmup.svg: the live dashboard 900 s into sequences/warmup_hwfet.mnv, rendered by
  rich's own SVG export of a terminal;
- images/report_warmup.png: that run's report.html in headless Chromium (Debian's package).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from rich.console import Console

from maneuver.plan import check_sequence
from maneuver.report.reports import write_reports
from maneuver.report.result import write_result
from maneuver.scheduler.runner import RunOptions, Runner
from maneuver.tui import Dashboard

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def main() -> None:
    (HERE / "images").mkdir(exist_ok=True)
    plan = check_sequence(ROOT / "sequences" / "warmup_hwfet.mnv")
    board = Dashboard(plan.sequence.name, plan.bench.name)
    shot: dict[str, str] = {}

    def observe(snap):
        board.observe(snap)
        if snap.t_s >= 900.0 and "svg" not in shot:
            console = Console(record=True, width=110, file=open("/dev/null", "w"), force_terminal=True)
            console.print(board)
            shot["svg"] = console.export_svg(title="maneuver run sequences/warmup_hwfet.mnv")

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        res = Runner(plan, RunOptions(out_dir=out, observer=observe, publish_every_s=0.5)).run()
        write_result(res, out)
        write_reports(out, mdf=False)
        (HERE / "images" / "tui_warmup.svg").write_text(shot["svg"], encoding="utf-8")
        browser = shutil.which("chromium")
        if browser is None:
            raise SystemExit("no chromium: apt-get install chromium")
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={Path(d) / 'profile'}", "--window-size=1100,1000",
                        f"--screenshot={HERE / 'images' / 'report_warmup.png'}", (out / "report.html").as_uri()],
                       check=True, capture_output=True, timeout=120)
    print("docs/images/tui_warmup.svg, docs/images/report_warmup.png")


if __name__ == "__main__":
    main()
