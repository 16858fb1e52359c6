"""Issue 17 (item 1) and issue 16 (item 2): report.html answers first, shows what was judged, stays
small, imports nothing heavy, and opens in headless Chromium with its key figures and failures on the
page and no JavaScript error (DevTools protocol over a pipe: tests/headless.py)."""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from headless import Browser
from maneuver.plan import check_sequence
from maneuver.report.html import html_report
from maneuver.report.html.data import COLUMNS, decimate
from maneuver.report.reports import write_reports
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles"
# a coastdown judged so tightly that bands fail, then a statement that times out and a step never run
FAILING = f'sequence "tight"\nvehicle "{VEH / "sedan_1600.toml"}"\n' + """
step cd:
    shift neutral
    repeat 2:
        accelerate to 130 km/h
        coastdown from 125 km/h to 15 km/h
    check band_time within 0.02 %
    check max speed < 135 km/h
step after:
    accelerate to 140 km/h timeout 2 s
step never:
    wait 1 s
"""
# UDDS judged by the EPA window only: the compact leaves the WLTP window once, which must not be drawn
UDDS_EPA = f'sequence "UDDS, EPA window"\nvehicle "{VEH / "compact_1l0_mt.toml"}"\n' + """
step udds:
    shift auto
    drive cycle UDDS
    check trace within epa window
    check rmsse < 0.8 km/h
"""


def _run(out: Path, seq: Path) -> Path:
    run_plan(check_sequence(seq), out, RunOptions())
    write_reports(out, ("report.html", "junit.xml"))
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("runs")
    (d / "failing.mnv").write_text(FAILING)
    (d / "udds.mnv").write_text(UDDS_EPA)
    return {"coastdown": _run(d / "coastdown", ROOT / "sequences" / "coastdown.mnv"),
            "warmup_hwfet": _run(d / "warmup_hwfet", ROOT / "sequences" / "warmup_hwfet.mnv"),
            "failing": _run(d / "failing", d / "failing.mnv"),
            "udds": _run(d / "udds", d / "udds.mnv")}


def _result(run: Path) -> dict:
    return json.loads((run / "result.json").read_text())


def _charts(run: Path) -> list[dict]:
    return _charts_of((run / "report.html").read_text())


# ---- without a browser ------------------------------------------------------------------------
def test_the_page_is_self_contained_and_written_again_byte_for_byte(runs):
    page = (runs["coastdown"] / "report.html").read_text()
    assert not re.search(r"""(src|href)=['"]?(https?:|//)""", page) and "<link" not in page  # nothing to fetch
    assert "uPlot" in page and "MIT" in page  # the library is inside, with its licence notice
    assert html_report(runs["coastdown"]) == page


def test_text_of_the_run_cannot_inject_markup(runs, tmp_path):
    """A sequence is untrusted input: its name, a trace's name and messages land in the page escaped,
    in the HTML and in the charts' data."""
    import html

    evil = "</script><img src=x onerror=alert(1)><script>alert(2)</script>"
    run = tmp_path / "run"
    shutil.copytree(runs["udds"], run)
    r = _result(run)
    r["sequence"]["name"] = evil
    r["steps"][0]["traces"][0]["cycle"] = evil
    r["steps"][0]["traces"][0]["segments"][0]["name"] = evil  # a chart's mark label
    r["steps"][0]["criteria"][0]["message"] = evil
    (run / "result.json").write_text(json.dumps(r))
    page = html_report(run)
    assert "<img" not in page and "alert(2)</script>" not in page
    assert page.count("<script") == (runs["udds"] / "report.html").read_text().count("<script")
    assert html.escape(evil) in page  # shown, as text
    assert evil in json.dumps([m.get("label") for c in _charts_of(page) for m in c["marks"]])


def _charts_of(page: str) -> list[dict]:
    return json.loads(re.search(r"id='maneuver-chart-data'>(.*?)</script>", page, re.S).group(1))


def test_decimation_keeps_every_bucket_s_extremes_and_bounds_the_points():
    t = np.arange(0.0, 7200.0, 0.1)  # a two-hour run at 10 Hz
    v = 50 + 30 * np.sin(t / 40.0)
    v[43210] = 140.0  # one sample spikes
    v[50000] = -5.0
    dec = decimate(t, v)
    assert len(dec.idx) <= 2 * COLUMNS + 2 < len(t) / 20
    assert {43210, 50000, 0, len(t) - 1} <= set(dec.idx.tolist())
    kept = dec.take(v)
    assert kept.max() == 140.0 and kept.min() == -5.0
    upper = dec.upper(v + 1.0)  # an upper bound is the bucket's largest, never less than a sample inside
    b = np.searchsorted(dec.starts, 43210, side="right") - 1
    assert upper[dec.bucket == b].min() == 141.0
    short = decimate(t[:100], v[:100])
    assert short.idx.tolist() == list(range(100))  # short traces keep every sample


def test_every_chart_holds_a_bounded_number_of_points(runs):
    for name, run in runs.items():
        for spec in _charts(run):
            assert len(spec["data"][0]) <= 2 * COLUMNS * 2 + 2, (name, spec["id"])
            assert all(len(y) == len(spec["data"][0]) for y in spec["data"]), (name, spec["id"])


def test_the_epa_window_is_drawn_as_the_regulation_draws_it():
    """2 mph above the highest and below the lowest target point within +-1 s (40 CFR 86.115-78)."""
    from maneuver.report.html.traces import envelope

    t = np.arange(0.0, 20.0, 0.1)
    target = np.where(t >= 10.0 - 1e-9, 50.0, 0.0)  # a step at 10 s
    hi, lo = envelope(target, 1.0, 0.1)
    at = {round(x, 1): i for i, x in enumerate(t)}
    assert hi[at[8.9]] == 0.0 and hi[at[9.0]] == 50.0  # the step is within 1 s ahead
    assert lo[at[10.9]] == 0.0 and lo[at[11.0]] == 50.0  # the standstill is within 1 s behind


def test_a_drive_cycle_draws_only_the_windows_it_checks(runs):
    r = _result(runs["udds"])
    tr = r["steps"][0]["traces"][0]
    assert tr["windows"]["wltp"]["violations"] >= 1 and tr["windows"]["epa"]["violations"] == 0  # the premise
    speed = next(s for s in _charts(runs["udds"]) if any(x["label"] == "driven" for x in s["series"]))
    labels = [x["label"] for x in speed["series"]]
    assert "EPA window, upper" in labels and not any("WLTP" in x for x in labels)
    assert not [m for m in speed["marks"] if m["kind"] == "xspan"]  # the WLTP excursion is not shaded
    page = (runs["udds"] / "report.html").read_text()
    assert "2 mph above the highest and below the lowest target within +-1 s" in page and "+- 2 km/h" not in page
    target = np.array(speed["data"][labels.index("target") + 1])
    upper = np.array(speed["data"][labels.index("EPA window, upper") + 1])
    lower = np.array(speed["data"][labels.index("EPA window, lower") + 1])
    assert (upper >= target + 2 * 1.609344 - 0.002).all() and (lower <= target - 2 * 1.609344 + 0.002).all()


def test_html_report_imports_nothing_heavy(runs):
    code = ("import sys; from pathlib import Path; from maneuver.report.html import html_report; "
            f"html_report(Path({str(runs['warmup_hwfet'])!r})); "
            "print(sorted(m for m in ('matplotlib', 'scipy', 'asammdf', 'pandas') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


# ---- in headless Chromium ---------------------------------------------------------------------
def chromium() -> str:
    """Debian's chromium, installed here if it is not there yet; the test skips only if it cannot be."""
    found = shutil.which("chromium")
    if found:
        return found
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        pytest.skip("no chromium, and no apt-get run as root to install it")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        subprocess.run(["apt-get", "update", "-qq"], check=True, capture_output=True, timeout=300, env=env)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium"], check=True, capture_output=True, timeout=600,
                       env=env)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as e:
        pytest.skip(f"chromium cannot be installed here: {e}")
    return shutil.which("chromium") or pytest.skip("apt-get installed no chromium")


@pytest.fixture(scope="module")
def images(tmp_path_factory) -> Path:
    """Where the screenshots go: docs/images when docs/screenshots.py runs these tests
    (MANEUVER_DOCS_IMAGES), a temporary folder otherwise."""
    where = os.environ.get("MANEUVER_DOCS_IMAGES")
    return Path(where) if where else tmp_path_factory.mktemp("shots")


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    with Browser(chromium(), tmp_path_factory.mktemp("chromium") / "profile") as b:
        yield b


_DRAWN = """[...document.querySelectorAll('.uplot canvas')].map(c => {
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0;
  for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && Math.max(d[i], d[i+1], d[i+2]) - Math.min(d[i], d[i+1], d[i+2]) > 60) n++;
  return n; })"""


def _open(browser: Browser, run: Path, shot: Path, section: str | None = None, height: int = 1400):
    """-> the page's text; asserts that it raised nothing, fetched nothing and drew every chart; the
    screenshot `shot` shows `height` px from the top of `section` (the page's top if None)."""
    page = browser.open((run / "report.html").as_uri())
    try:
        assert page.errors == []
        assert page.evaluate("performance.getEntriesByType('resource').length") == 0  # self-contained
        n = len(_charts(run))
        assert page.evaluate("document.documentElement.dataset.charts") == str(n)
        assert page.evaluate("document.querySelectorAll('.chart .uplot').length") == n
        drawn = page.evaluate(_DRAWN)
        assert len(drawn) == n and min(drawn) > 200, drawn  # each canvas has coloured pixels: its series
        top = page.evaluate(f"document.querySelector('{section}').getBoundingClientRect().top + scrollY") \
            if section else 0
        page.screenshot(shot, top, height)
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        text = [page.evaluate(f"document.querySelector('{q}').innerText") for q in ("body", "#key-figures")]
        return [re.sub(r"\n+", "\n", x) for x in text]
    finally:
        page.close()


def test_a_coastdown_report_shows_its_fitted_coefficients_in_chromium(runs, browser, images):
    text, key = _open(browser, runs["coastdown"], images / "report_coastdown.png", None, 1500)
    r = _result(runs["coastdown"])
    step = r["steps"][1]
    assert text.startswith("Coastdown 125 -> 15 km/h\nPASSED")
    for c in step["coastdowns"]:  # per coastdown, in the key figures
        assert f"coastdown {c['index']}\t{c['fit']['f0_N']:.2f}\t{c['fit']['f1_N_per_kmh']:.4f}\t" \
               f"{c['fit']['f2_N_per_kmh2']:.5f}" in key
    st = step["statistics"]["fit"]
    assert f"{st['f0_N']['mean']:.2f} ± {st['f0_N']['stdev']:.2g}" in key  # mean +- sd
    target = r["vehicle"]["target"]
    assert f"target\t{target['f0_N']:.2f}\t{target['f1_N_per_kmh']:.4f}\t{target['f2_N_per_kmh2']:.5f}" in key
    err = st["f0_N"]["mean"] - target["f0_N"]
    assert f"{err:+.2f} ({100 * err / target['f0_N']:+.2f} %)" in key  # the error of the mean
    assert "Band-time error: what the band-time checks judged" in key and "Speed against time" in key
    assert "None: every statement completed and every check passed." in text
    energy = r["energy"]  # where the energy went (item 2): every component of both ledgers, the run's
    assert "Where the energy went" in text
    page = browser.open((runs["coastdown"] / "report.html").as_uri())
    try:
        top = page.evaluate("document.querySelector('#energy').getBoundingClientRect().top + scrollY")
        page.screenshot(images / "report_energy.png", top, 560)
        assert page.errors == []
    finally:
        page.close()
    for ledger in ("plant", "road"):
        for k, v in energy[ledger].items():
            if k.endswith("_kJ") and k != "residual_kJ":
                assert f"\t{v:.1f}\t" in text, (ledger, k)


def test_a_drive_cycle_report_shows_every_j2951_rating_in_chromium(runs, browser, images):
    for name in ("warmup_hwfet", "udds"):
        text, key = _open(browser, runs[name], images / f"report_{name.split('_')[0]}.png", "#key-figures", 1150)
        tr = _result(runs[name])["steps"][0]["traces"][0]
        for part in [tr] + tr["segments"]:
            j = part["j2951"]
            row = "\t".join(f"{j[k]:.3f}" for k in ("er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct", "rmsse_kmh"))
            assert row in key, (name, part.get("name"))
        assert "EPA\n" in key and "WLTP" not in key  # only the window the step checks
        assert "EPA window, upper" in text  # the chart's legend


def test_the_failures_are_on_the_page_in_chromium(runs, browser, images):
    text, _ = _open(browser, runs["failing"], images / "report_failed.png", "#failures", 700)
    r = _result(runs["failing"])
    assert text.startswith("tight\nFAILED\n" + r["reason"])
    failures = text[text.index("\nFailures\n"):text.index("\nEvents that matter\n")]
    failed = [c for s in r["steps"] for c in s["criteria"] if c["verdict"] == "failed"]
    assert len(failed) >= 2
    for c in failed:  # each with expected, actual, unit and time
        assert f"{c['name']}\t{c['expected']}\t{c['actual']:.6g}\t{c['unit']}\t{c['time_s']:.2f}\t{c['message']}" \
               in failures
    after = next(s for s in r["steps"] if s["name"] == "after")
    assert after["verdict"] == "failed" and f"after\tfailed\t{after['end_s']:.2f}\t{after['message']}" in failures
    assert "Not run: never." in text


def test_the_browser_check_sees_a_javascript_error(runs, browser, tmp_path):
    """The check above can fail: a page whose chart data is broken raises, and the test sees it."""
    page = (runs["coastdown"] / "report.html").read_text()
    (tmp_path / "broken.html").write_text(page.replace('"series":[', '"series":null,"was":[', 1))
    p = browser.open((tmp_path / "broken.html").as_uri())
    try:
        assert any("TypeError" in e for e in p.errors), p.errors
        assert p.evaluate("document.documentElement.dataset.charts") == str(len(_charts(runs["coastdown"])) - 1)
    finally:
        p.close()


# ---- the morning index (issue 17 items 5 and 7) -------------------------------------------------
NIGHT_MATRIX = """name = "nightly"
workers = 2
[[runs]]
sequences = ["short.mnv", "tight.mnv", "gear.mnv"]
vehicles = ["sedan_1600.toml", "van_3300.toml"]
noise = false
"""
# judged within 10 % the first night; the second night someone tightens it to 0.01 %: both runs fail
TIGHT = """sequence "tight coastdown"
vehicle "sedan_1600.toml"
step cd:
    shift neutral
    accelerate to 62 km/h
    coastdown from 60 km/h to 30 km/h in bands of 10 km/h
    check band_time within {tol} %
"""
# sound with its own car (a gearbox), not applicable to the matrix's (neither has one)
GEAR = 'sequence "gear"\nvehicle "compact_1l0_mt.toml"\nstep s:\n    shift to gear 1\n    hold 20 km/h for 2 s\n'


@pytest.fixture(scope="module")
def nights(tmp_path_factory) -> dict:
    """Three recorded nights: the second tightens a sequence and changes the van's losses."""
    from history_backends import small_batch

    from maneuver.cli import main

    d = tmp_path_factory.mktemp("nights")
    folder = d / "in"
    small_batch(folder)
    (folder / "m.toml").write_text(NIGHT_MATRIX)
    (folder / "gear.mnv").write_text(GEAR)
    shutil.copy(VEH / "compact_1l0_mt.toml", folder)
    van = folder / "van_3300.toml"
    good = van.read_text()
    db = str(d / "results.sqlite")
    outs = []
    for night in range(3):
        (folder / "tight.mnv").write_text(TIGHT.format(tol="10" if night == 0 else "0.0001"))
        van.write_text(good if night == 0 else re.sub(r"(?m)^(f0_N = )([0-9.]+)", lambda m: f"{m[1]}{float(m[2]) + 15}",
                                                   good, count=1))
        outs.append(d / f"night{night + 1}")
        main(["regress", str(folder / "m.toml"), "--out", str(outs[-1]), "--quiet", "--db", db])
    return {"outs": outs, "van": van, "tight": folder / "tight.mnv"}


def _index_text(browser: Browser, out: Path, shot: Path) -> str:
    page = browser.open((out / "index.html").as_uri())
    try:
        assert page.errors == []
        assert page.evaluate("performance.getEntriesByType('resource').length") == 0  # self-contained
        page.screenshot(shot, 0, 1300)
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        return re.sub(r"\n+", "\n", page.evaluate("document.body.innerText"))
    finally:
        page.close()


def test_the_morning_index_answers_first_in_chromium(nights, browser, images):
    out = nights["outs"][1]
    batch = json.loads((out / "batch.json").read_text())
    text = _index_text(browser, out, images / "index_morning.png")
    head, attention = text[:text.index("\nNeeds attention")], text[text.index("\nNeeds attention"):]
    attention, rest = attention[:attention.index("\nTrends over")], attention[attention.index("\nTrends over"):]
    assert head.startswith("nightly\nFAILED\n4 runs: 2 failed, 2 passed; 2 pairs not applicable")
    assert re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC · maneuver \S+ · host \S+", head)
    failed = [r for r in batch["runs"] if r["verdict"] == "failed"]
    assert len(failed) == 2
    long_reasons = []
    for r in failed:  # new since the night before, with the whole reason and the changed sequence beside it
        row = next(line for line in attention.splitlines() if line.startswith(r["id"] + "\t"))
        assert "\tnew (was passed)\t" in row and r["message"].split("\n")[0] in attention
        result = json.loads((out / r["folder"] / "result.json").read_text())
        bad = [c for s in result["steps"] for c in s["criteria"] if c["verdict"] == "failed"]
        assert bad and all(c["message"] in attention for c in bad)  # whole
        long_reasons += [c["message"] for c in bad if len(c["message"]) > 90]
    assert long_reasons  # a reason the old page cut at about 90 characters
    assert f"sequence {nights['tight']} (sha256" in attention
    assert "short__van_3300\tpassed drifted" in attention and f"vehicle {nights['van']} (sha256" in attention
    # its band error drifted, named by its check, in absolute terms and as a factor (0.03 % -> 4 %)
    assert re.search(r"cd: band_time within 10 % \(coastdown 1\), %\t[0-9.]+\t[0-9.]+\t\+[0-9.]+\tx[0-9.]+", attention)
    assert "duration" not in attention and "\nverdict\tpassed" not in attention  # verdicts are the rows
    assert "short__sedan_1600" not in attention  # nothing changed under it
    assert attention.index("tight__") < attention.index("short__van_3300")  # new failures first
    assert "2 nights recorded" in rest and "Not applicable: 2 sequence-vehicle pairs" in rest
    na = [r for r in batch["runs"] if r["verdict"] == "not applicable"]
    source = (out / "index.html").read_text()
    assert len(na) == 2 and all(html.escape(r["message"].split("\n")[0]) in source for r in na)
    # the pairs are folded: their reasons are not shown until opened
    page = browser.open((out / "index.html").as_uri())
    try:
        assert page.evaluate("document.querySelector('#not-applicable details').open") is False
    finally:
        page.close()


def test_three_nights_draw_a_trend_and_count_the_failing_nights(nights, browser, tmp_path):
    text = _index_text(browser, nights["outs"][2], tmp_path / "night3.png")
    attention = text[text.index("\nNeeds attention"):text.index("\nTrends over")]
    assert "tight__sedan_1600\tfailed\tfailing 2 nights" in attention
    assert "Fixed since the night before" not in attention  # nothing was
    trends = text[text.index("\nTrends over"):]
    assert "3 nights recorded" in trends and "short__van_3300\tcd: coastdown 1, fitted f0, N" in trends
