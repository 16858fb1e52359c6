from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from maneuver.plan import Plan, check_model
from maneuver.dsl.parser import parse
from maneuver.params.vehicle import Vehicle, load_vehicle
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

from history_backends import db_target, postgres_server  # noqa: F401  (the results database's backends)

ROOT = Path(__file__).resolve().parent.parent
# the vehicles that stand on the single-axle bench (all-wheel drive needs a 4x4: test_four_wheels)
VEHICLES = [p for p in sorted((ROOT / "vehicles").glob("*.toml")) if 'driven_axle = "both"' not in p.read_text()]


def plan_from_text(text: str, tmp_path: Path, vehicle: Path | None = None, **kw) -> Plan:
    """Write a sequence next to a copy-free reference to the shipped vehicles and check it."""
    seq_path = tmp_path / "seq.mnv"
    seq_path.write_text(text, encoding="utf-8")
    return check_model(parse(text, seq_path), vehicle_override=vehicle or ROOT / "vehicles" / "sedan_1600.toml", **kw)


def with_vehicle(plan: Plan, vehicle: Vehicle) -> Plan:
    return dataclasses.replace(plan, vehicle=vehicle)


def run(plan: Plan, noise: bool = False, out: Path | None = None):
    return run_plan(plan, out, RunOptions(noise=noise))


COASTDOWN_ONLY = """
sequence "one coastdown"
step cd:
    shift neutral
    accelerate to 130 km/h
    hold 130 km/h for 2 s
    coastdown from 125 km/h to 15 km/h in bands of 10 km/h
"""


@pytest.fixture(params=VEHICLES, ids=lambda p: p.stem)
def vehicle_path(request) -> Path:
    return request.param


@pytest.fixture
def sedan() -> Vehicle:
    return load_vehicle(ROOT / "vehicles" / "sedan_1600.toml")


@pytest.fixture(autouse=True, scope="session")
def _private_data_folder(tmp_path_factory):
    """Every `maneuver run` and `regress` records into the results database under the user's data
    folder by default: the tests' go into a folder of their own, never the real user's."""
    import os

    old = os.environ.get("XDG_DATA_HOME")
    os.environ["XDG_DATA_HOME"] = str(tmp_path_factory.mktemp("xdg-data"))
    yield
    if old is None:
        os.environ.pop("XDG_DATA_HOME", None)
    else:
        os.environ["XDG_DATA_HOME"] = old


@pytest.fixture(autouse=True, scope="session")
def _no_lab_config(tmp_path_factory):
    """The user's lab config (params/lab.py) would change what the tests' sequences may name: the
    tests read none (a test that wants one sets MANEUVER_CONFIG itself)."""
    import os

    old = os.environ.get("MANEUVER_CONFIG")
    os.environ["MANEUVER_CONFIG"] = str(tmp_path_factory.mktemp("no-config") / "lab.toml")
    yield
    if old is None:
        os.environ.pop("MANEUVER_CONFIG", None)
    else:
        os.environ["MANEUVER_CONFIG"] = old
