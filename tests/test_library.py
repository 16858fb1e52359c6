"""The worked example of docs/language.md (issue 19, item 8): three shipped sequences rewritten on
the shared procedures of sequences/library/coastdowns.mnv give the same result.json bytes as the
originals, apart from what names the files, the lines of the monitors, and the procedures (each
step's `calls`)."""

from __future__ import annotations

import json
import os

import pytest

from maneuver.plan import check_sequence
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

from conftest import ROOT

PAIRS = ["coastdown", "road_load_setting", "road_load_setting_van"]


def result_bytes(rel: str, out) -> bytes:
    run_plan(check_sequence(rel), out, RunOptions(noise=True))  # as `maneuver run` does: noise on
    return (out / "result.json").read_bytes()


@pytest.mark.parametrize("name", PAIRS)
def test_a_sequence_on_shared_procedures_gives_the_originals_result(name, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the outputs name the paths as given: relative ones, as the golden outputs
    original = result_bytes(f"sequences/{name}.mnv", tmp_path / "original")
    shared = result_bytes(f"sequences/library/{name}.mnv", tmp_path / "shared")
    data = json.loads(shared)
    calls = {s["name"]: s.pop("calls") for s in data["steps"]}
    assert calls and all(calls.values())  # every step names the procedures it calls, and where
    for line in calls.values():
        assert all(c["line"] > 0 and c["procedure"] for c in line)
    # the files' names and the lines things stand on are the only other differences
    first = json.loads(original)
    assert dump(first) == original  # (a dump gives the file's very bytes)
    for d in (first, data):
        for mon in d["monitors"]:
            mon.pop("line")  # the monitor blocks stand lower in the longer originals
    text = dump(data).decode("utf-8").replace(f"sequences/library/{name}.mnv", f"sequences/{name}.mnv")
    text = text.replace("sequences/library/../../vehicles/", "sequences/../vehicles/")
    assert text.encode("utf-8") == dump(first)


def dump(data) -> bytes:
    return (json.dumps(data, indent=2, sort_keys=False) + "\n").encode("utf-8")  # as report/result.py writes it


def test_the_shared_file_checks_alone_and_cannot_run():
    assert check_sequence(os.path.relpath(ROOT / "sequences" / "library" / "coastdowns.mnv")) is None
