"""A corpus of broken sequences (tests/data/broken/): `maneuver check` reports every independent
error of a file at once, sorted by position, each at its line and column (issue 19, item 4)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from maneuver.dsl.recover import parse_all
from maneuver.errors import SourceErrors
from maneuver.plan import check_sequence

BROKEN = Path(__file__).parent / "data" / "broken"

#: file -> every error `check` reports: (line, column, the message's start)
EXPECTED = {
    "syntax_many.mnv": [
        (2, 1, "unknown keyword 'vehicel'"),
        (7, 5, "unknown keyword 'hodl'"),
        (8, 10, "missing unit after the number 5"),
        (12, 5, "checks belong to a step"),
        (13, 17, "unknown unit 'kmh'"),
        (19, 9, "checks belong to the step, not inside a repeat"),
        (21, 8, "unknown word 'd'"),
        (23, 1, "checks belong to a step"),
    ],
    "tabs.mnv": [
        (6, 1, "tab at column 1: indent with spaces"),
        (10, 10, "the hold speed must be a speed"),
        (12, 3, "tab at column 3: indent with spaces"),
    ],
    "mixed.mnv": [
        (5, 10, "the hold speed must be a speed (km/h, mph, m/s), got 50 kg (a mass)"),
        (6, 36, "a timeout must be greater than zero, got 0 s"),
        (7, 15, "unknown keyword 'form'"),
        (11, 31, "a coastdown runs downwards: V2 (80 km/h) must be below V1 (50 km/h)"),
        (12, 5, "drive cycle needs the driver robot"),
        (12, 17, "unknown drive cycle 'wltp'"),
        (14, 1, "a step named 'a' already exists"),
        (15, 10, "the wait must be greater than zero, got -1 s"),
    ],
    "missing_files.mnv": [
        (2, 9, "vehicle file not found: vehicles/sedan_160.toml"),
        (5, 22, "road profile not found: tests/data/broken/profiles/hill.csv"),
        (6, 17, "trace file not found: sequences/wltc.csvv"),
    ],
    "params.mnv": [
        (6, 7, "'speed' is a signal's name; a parameter needs a name of its own"),
        (9, 19, "the target speed 225 km/h exceeds the bench's speed limit of 200 km/h"),
        (10, 22, "unknown parameter 'settl'"),
        (11, 12, "'passes' = 2 s stands where a count stands"),
        (13, 10, "the hold speed must be a speed (km/h, mph, m/s), got 30 s (a time)"),
    ],
    "foresight.mnv": [
        (6, 19, "145 km/h cannot pass: a monitor stops the run at 140 km/h"),
        (8, 20, "142 km/h (a coastdown starts above V1) cannot pass: a monitor stops the run at 140 km/h"),
        (10, 20, "the step's timeout of 1 min is shorter than the 202.7 s its statements take at the least"),
        (13, 36, "a timeout of 1 min is shorter than the 122.7 s the statement takes at the least"),
        (17, 17, "129.2 km/h (the top of US06) cannot pass: a monitor stops the run at 125 km/h"),
        (17, 17, "US06 asks 57 kW at the wheels at 577 s (72 km/h, 2.15 m/s^2), more than the 53 kW"),
        (17, 30, "a timeout of 5 min is shorter than the 600.0 s the statement takes at the least"),
    ],
}

#: file -> {an error's line: the (line, column) of each of its notes (where a value came from, a call,
#: the monitor that forbids a set point, the statement a timeout cannot cover)}
NOTES = {
    "params.mnv": {9: [(3, 7)], 11: [(5, 7)], 13: [(4, 7)]},
}
#: ... or, for a file with several errors on a line, a list of each error's notes in order
NOTES_IN_ORDER = {
    "foresight.mnv": [[(21, 5)], [(21, 5)], [(13, 5)], [(13, 5)], [(22, 5)], [(2, 9)], [(17, 5)]],
}

LIB = "tests/data/broken/lib/"
#: a sequence whose errors are partly in the files it uses: (file, line, column, message's start,
#: [(file, line, column) of each note])
USE_ERRORS = [
    (LIB + "cycle_b.mnv", 1, 5, "a cycle of use: tests/data/broken/lib/cycle_a.mnv -> tests/data/broken/lib/"
                                "cycle_b.mnv -> tests/data/broken/lib/cycle_a.mnv",
     [(LIB + "cycle_a.mnv", 1, 5), ("use_errors.mnv", 2, 5)]),
    ("use_errors.mnv", 3, 5, "used file not found: tests/data/broken/lib/warmup.mnv", []),
    (LIB + "warmups.mnv", 5, 19, "the target speed 250 km/h exceeds the bench's speed limit", [("use_errors.mnv", 7, 5)]),
    ("use_errors.mnv", 8, 5, "unknown procedure 'warm_upp'", []),
    ("use_errors.mnv", 9, 5, "the procedure 'needs' needs a value for 'speed'", []),
    (LIB + "warmups.mnv", 5, 19, "the target speed 250 km/h exceeds the bench's speed limit",
     [("use_errors.mnv", 10, 5)]),
    ("use_errors.mnv", 10, 13, "the procedure 'warm_up' has no parameter 'sped'", []),
    ("use_errors.mnv", 10, 35, "the hold duration must be a time (s, min, h), got 5 kg (a mass)",
     [(LIB + "warmups.mnv", 4, 20)]),
    (LIB + "warmups.mnv", 11, 5, "the procedure 'again' calls itself", [("use_errors.mnv", 11, 5)]),
    ("use_errors.mnv", 13, 9, "the procedure 'checked' has checks, and checks belong to the step", []),
]


def errors_of(name: str) -> list:
    with pytest.raises(SourceErrors) as info:
        check_sequence(os.path.relpath(BROKEN / name))
    return info.value.errors


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_error_of_a_broken_file_at_its_line_and_column(name):
    found = errors_of(name)
    assert [(e.span.line, e.span.column) for e in found] == [(line, col) for line, col, _ in EXPECTED[name]]
    in_order = NOTES_IN_ORDER.get(name)
    for k, (e, (_, _, start)) in enumerate(zip(found, EXPECTED[name])):
        assert e.message.startswith(start), (e.message, start)
        notes = in_order[k] if in_order else NOTES.get(name, {}).get(e.span.line, [])
        assert [(n.span.line, n.span.column) for n in e.notes] == notes, e.render()


def test_the_corpus_is_all_here():
    assert {p.name for p in BROKEN.glob("*.mnv")} == set(EXPECTED) | {"use_errors.mnv"}


def test_errors_in_used_files_point_at_their_line_and_at_the_call():
    main = os.path.relpath(BROKEN / "use_errors.mnv")
    found = errors_of("use_errors.mnv")

    def name(path: str) -> str:
        return "use_errors.mnv" if path == main else path

    assert [(name(e.path), e.span.line, e.span.column) for e in found] == [x[:3] for x in USE_ERRORS]
    for e, (_, _, _, start, notes) in zip(found, USE_ERRORS):
        assert e.message.startswith(start), (e.message, start)
        assert [(name(n.path), n.span.line, n.span.column) for n in e.notes] == notes, e.render()


def test_a_misplaced_check_says_checks_belong_to_a_step():
    (in_monitor,) = [e for e in errors_of("syntax_many.mnv") if e.span.line == 12]
    assert "a monitor block holds conditions" in in_monitor.hint
    (at_top,) = [e for e in errors_of("syntax_many.mnv") if e.span.line == 23]
    assert at_top.hint == "indent the check under the step whose measurements it judges"


def test_a_missing_file_is_named_normalised_with_the_nearest_names():
    vehicle = errors_of("missing_files.mnv")[0]
    assert ".." not in vehicle.message
    assert vehicle.hint.startswith("did you mean 'vehicles/sedan_1600.toml'")
    trace = errors_of("missing_files.mnv")[2]
    assert trace.hint.startswith("did you mean 'sequences/wltc.mnv'")


def test_recovery_goes_on_after_an_error_and_stops_before_an_echo():
    parsed = parse_all("step a:\n    hodl 80 km/h for 10 s\nstep b:\n    wait 1 s\n", "t.mnv")
    assert [(e.span.line, e.message) for e in parsed.errors] == [(2, "unknown keyword 'hodl'")]
    only = parse_all("step a:\nwait 1 s\n", "t.mnv")  # the step's one line is the error: nothing more to say
    assert [(e.span.line, e.span.column) for e in only.errors] == [(2, 1)] and only.sequence is None


def test_stand_ins_leave_the_good_lines_as_they_were():
    parsed = parse_all("step a:\n    hodl 80 km/h for 10 s\n    wait 3 s\nmonitor:\n    sped < 3 kmh else stop\n", "t.mnv")
    assert len(parsed.errors) == 2 and parsed.holes == {2, 5}
    step = parsed.sequence.steps[0]
    assert step.body[1].duration.value == 3.0 and step.body[1].span.line == 3
    assert parsed.sequence.source.splitlines()[1] == "    hodl 80 km/h for 10 s"  # the text as written


def test_cli_check_prints_every_error_and_the_count():
    env = dict(os.environ, NO_COLOR="1")
    proc = subprocess.run([sys.executable, "-m", "maneuver", "check", str(BROKEN / "mixed.mnv")], capture_output=True,
                          text=True, env=env, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    heads = re.findall(r"^.*?:(\d+):(\d+): error: ", proc.stderr, re.M)
    assert [(int(a), int(b)) for a, b in heads] == [(line, col) for line, col, _ in EXPECTED["mixed.mnv"]]
    assert proc.stderr.rstrip().endswith(f"{BROKEN / 'mixed.mnv'}: 8 errors")
