"""The screenshots in docs/reports.md, made again:

    python docs/screenshots.py

- images/tui_warmup.svg: the live dashboard 900 s into sequences/warmup_hwfet.mnv, rendered by
  rich's own SVG export of a terminal;
- images/report_coastdown.png: the answer and the key figures of sequences/coastdown.mnv's
  report.html;
- images/report_warmup.png: the key figures of the warm-up's report.html (two HWFETs, EPA window);
- images/report_failed.png: the failures of a coastdown judged at 0.02 % (bands fail), with a
  statement that times out.

The pages are opened in headless Chromium (Debian's package) through tests/headless.py, the same
DevTools client the tests use (tests/test_report_html.py), which also checks that no JavaScript
error occurred.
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
from headless import Browser, find_chromium  # noqa: E402

FAILING = f'sequence "Coastdown judged at 0.02 %"\nvehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\n' + """
step coastdowns:
    shift neutral
    repeat 2:
        accelerate to 130 km/h
        coastdown from 125 km/h to 15 km/h
    check band_time within 0.02 %
    check f0 within 0.01 % of target
step top_speed:
    accelerate to 140 km/h timeout 2 s
"""


def run(out: Path, seq: Path, **options) -> Path:
    run_plan(check_sequence(seq), out, RunOptions(**options))
    write_reports(out, ("report.html", "junit.xml"))
    return out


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


def shoot(browser: Browser, run_dir: Path, png: str, section: str | None, height: int) -> None:
    page = browser.open((run_dir / "report.html").as_uri())
    if page.errors:
        raise SystemExit(f"{run_dir / 'report.html'}: {page.errors}")
    top = page.evaluate(f"document.querySelector('{section}').getBoundingClientRect().top + scrollY") if section else 0
    page.screenshot(HERE / "images" / png, top, height)
    page.close()


def main() -> None:
    (HERE / "images").mkdir(exist_ok=True)
    exe = find_chromium()
    if exe is None:
        raise SystemExit("no chromium: apt-get install chromium")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        (tmp / "failing.mnv").write_text(FAILING)
        warmup = tui_svg(tmp / "warmup")
        coastdown = run(tmp / "coastdown", ROOT / "sequences" / "coastdown.mnv")
        failing = run(tmp / "failing", tmp / "failing.mnv")
        with Browser(exe, tmp / "profile") as b:
            shoot(b, coastdown, "report_coastdown.png", None, 1500)
            shoot(b, warmup, "report_warmup.png", "#key-figures", 1150)
            shoot(b, failing, "report_failed.png", "#failures", 700)
    print("docs/images/tui_warmup.svg, report_coastdown.png, report_warmup.png, report_failed.png")


if __name__ == "__main__":
    main()
