"""Issue 7 (in part): junit.xml and recording.mf4, written from a run folder's own files (report.html:
tests/test_report_html.py)."""

from __future__ import annotations

import csv
import html
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from asammdf import MDF
from junitparser import Error, Failure, JUnitXml, Skipped

from maneuver.plan import check_sequence
from maneuver.report.reports import write_reports
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles"
FAILING = f'sequence "tight"\nvehicle "{VEH / "sedan_1600.toml"}"\n' + """
step cd:
    shift neutral
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h
    check band_time within 0.001 %
    check max speed < 135 km/h
step after:
    accelerate to 140 km/h timeout 2 s
step never:
    wait 1 s
"""


@pytest.fixture(scope="module")
def failing_run(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("run")
    (d / "s.mnv").write_text(FAILING)
    out = d / "out"
    run_plan(check_sequence(d / "s.mnv"), out, RunOptions())
    write_reports(out)
    return out


def test_junit_has_a_case_per_step_and_criterion_with_the_failure(failing_run):
    result = json.loads((failing_run / "result.json").read_text())
    xml = JUnitXml.fromfile(str(failing_run / "junit.xml"))
    suite = next(iter(xml))
    cases = list(suite)
    criteria = [c for s in result["steps"] for c in s["criteria"]]
    assert len(cases) == len(result["steps"]) + len(criteria)
    assert suite.name == "tight" and suite.tests == len(cases)
    by_name = {c.name: c for c in cases}
    band = by_name["check band_time within 0.001 % (coastdown 1)"]
    failure = band.result[0]
    assert isinstance(failure, Failure) and failure.type == "band_time"
    failed = next(c for c in criteria if c["name"] == "check band_time within 0.001 % (coastdown 1)")
    assert failure.message == failed["message"]
    assert f"expected {failed['expected']}; actual" in failure.text and "%" in failure.text
    assert by_name["check max speed < 135 km/h during step"].result == []  # passed
    assert isinstance(by_name["step after"].result[0], Failure)  # its accelerate timed out
    assert isinstance(by_name["step never"].result[0], Skipped)
    assert suite.failures == sum(isinstance(c.result[0], Failure) for c in cases if c.result)
    assert not any(isinstance(r, Error) for c in cases for r in c.result)


def test_junit_validates_against_the_format_schema(failing_run, tmp_path):
    import xmlschema

    schema = xmlschema.XMLSchema(str(ROOT / "tests" / "data" / "junit.xsd"))
    schema.validate(str(failing_run / "junit.xml"))  # raises with the place on any deviation
    import re

    broken = re.sub(r'(<testcase [^>]*time=")[0-9.]+', r"\g<1>-1", (failing_run / "junit.xml").read_text(), count=1)
    (tmp_path / "bad.xml").write_text(broken)
    assert not schema.is_valid(str(tmp_path / "bad.xml"))  # the schema can fail


def test_an_aborted_step_is_a_junit_error(tmp_path):
    (tmp_path / "s.mnv").write_text(f'vehicle "{VEH / "sedan_1600.toml"}"\nstep a:\n    shift neutral\n'
                                    "    accelerate to 80 km/h until time > 1 h\nmonitor:\n    speed < 50 km/h else stop\n")
    run_plan(check_sequence(tmp_path / "s.mnv"), tmp_path / "o", RunOptions())
    write_reports(tmp_path / "o", ("report.html", "junit.xml"))
    case = next(c for c in next(iter(JUnitXml.fromfile(str(tmp_path / "o" / "junit.xml")))) if c.name == "step a")
    assert isinstance(case.result[0], Error) and "monitor: speed < 50 km/h" in case.result[0].message


def test_the_mdf4_file_reads_back_with_the_samples_units_and_events(failing_run):
    rows = list(csv.reader((failing_run / "recording.csv").open()))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    mdf = MDF(str(failing_run / "recording.mf4"))
    for i, name in enumerate(header[1:], 1):
        sig = mdf.get(name, raw=True)
        assert np.array_equal(sig.samples, data[:, i]) and np.array_equal(sig.timestamps, data[:, 0])
    assert mdf.get("gear").samples[0] == b"neutral"  # the gear's value-to-text conversion
    assert mdf.get("speed_kmh").unit == "km/h" and mdf.get("force_N").unit == "N"
    assert mdf.get("speed_kmh").comment == "roller surface speed from the encoder"
    events = [json.loads(x) for x in (failing_run / "events.jsonl").read_text().splitlines()]
    starts = [(e["step"], e["t_s"]) for e in events if e["event"] == "step_start"]
    mdf_starts = [(ev.name.split(" ", 1)[1], ev.value) for ev in mdf.events if ev.name.startswith("step_start")]
    assert [n for n, _ in mdf_starts] == [n for n, _ in starts] == ["cd", "after", "never"][:len(starts)]
    assert all(abs(a - b) <= 1e-3 for (_, a), (_, b) in zip(mdf_starts, starts))
    ends = [json.loads(ev.comment)["verdict"] for ev in mdf.events if ev.name.startswith("step_end")]
    assert ends[0] == "failed"
    mdf.close()


def test_reports_are_byte_identical_when_written_again(failing_run):
    before = {p: (failing_run / p).read_bytes() for p in ("junit.xml", "recording.mf4", "report.html")}
    write_reports(failing_run)
    assert before == {p: (failing_run / p).read_bytes() for p in before}


def test_maneuver_report_writes_them_again(failing_run):
    (failing_run / "junit.xml").unlink()
    (failing_run / "report.html").unlink()
    proc = subprocess.run([sys.executable, "-m", "maneuver", "report", str(failing_run)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (failing_run / "junit.xml").is_file()
    assert "<section id='failures'><h2>Failures</h2>" in (failing_run / "report.html").read_text()
    bad = subprocess.run([sys.executable, "-m", "maneuver", "report", str(failing_run / "nothing")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "holds no result.json" in bad.stderr and "Traceback" not in bad.stderr


def test_maneuver_plot_writes_a_png_of_the_channels_asked_for(failing_run):
    proc = subprocess.run([sys.executable, "-m", "maneuver", "plot", str(failing_run), "speed_kmh", "force_N",
                           "set_speed_kmh"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    png = Path(proc.stdout.strip())
    assert png == failing_run / "plot_speed_kmh_force_N_set_speed_kmh.png"
    head = png.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert (width, height) == (1100, 580)  # two panels: km/h (speed, set speed) and N (force)
    bad = subprocess.run([sys.executable, "-m", "maneuver", "plot", str(failing_run), "sped_kmh"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "did you mean 'speed_kmh'?" in bad.stderr and "Traceback" not in bad.stderr




# two coastdowns, two cycles (a short phase each) and a check written twice: every check its own name
REPEATED = f'sequence "repeated"\nvehicle "{VEH / "compact_1l0_mt.toml"}"\n' + """
step cd:
    shift neutral
    repeat 2:
        accelerate to 60 km/h
        coastdown from 50 km/h to 20 km/h
    check band_time within 5 %
    check f0 within 50 % of target
    check max speed < 135 km/h
    check max speed < 135 km/h
step cycles:
    shift auto
    repeat 2:
        drive cycle UDDS phase transient
    check trace within epa window
    check rmsse < 3 km/h
"""


def test_every_check_has_a_name_of_its_own_in_result_junit_terminal_and_html(tmp_path):
    import subprocess
    import sys

    from maneuver.report.html import html_report

    (tmp_path / "s.mnv").write_text(REPEATED)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                           "--junit", "--no-db", "--no-tui"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads((out / "result.json").read_text())
    names = [(s["name"], c["name"]) for s in result["steps"] for c in s["criteria"]]
    assert len(names) == len(set(names)) == 10, names
    cd, cycles = ([c["name"] for c in s["criteria"]] for s in result["steps"])
    assert "check band_time within 5 % (coastdown 2)" in cd and "check f0 within 50 % of target (coastdown 1)" in cd
    assert "check max speed < 135 km/h during step #2" in cd
    assert {"check trace within epa window (cycle 1)", "check rmsse < 3 km/h (cycle 2)"} <= set(cycles)
    cases = [c.name for c in next(iter(JUnitXml.fromfile(str(out / "junit.xml"))))]
    assert len(cases) == len(set(cases))  # CI tools key a case by its name: none merges
    page = html_report(out)
    assert all(html.escape(n) in page for _, n in names)
    terminal = proc.stdout.splitlines()  # the result table, one row per check (plain output never wraps)
    import re

    for _, n in names:
        cell = re.compile(r"│ " + re.escape(n.removeprefix("check ")) + r" +│")
        assert sum(bool(cell.search(line)) for line in terminal) == 1, (n, proc.stdout)


def test_the_terminal_gives_a_failed_step_s_reason_whole(tmp_path):
    """Issue 17: reasons are never cut, in the terminal either (the table wraps the cell)."""
    import re
    import subprocess
    import sys

    (tmp_path / "s.mnv").write_text(FAILING)
    proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out",
                           str(tmp_path / "out"), "--no-db", "--no-tui"], capture_output=True, text=True, timeout=300)
    message = next(s["message"] for s in json.loads((tmp_path / "out" / "result.json").read_text())["steps"]
                   if s["name"] == "cd")
    assert len(message) > 100
    cells = " ".join(m.strip() for line in proc.stdout.splitlines() if line.startswith("│")
                     for m in [line.split("│")[2]])  # the criterion column, row after row
    assert re.sub(r"\s+", " ", message) in re.sub(r"\s+", " ", cells), proc.stdout
