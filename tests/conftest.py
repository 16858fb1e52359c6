from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from maneuver.plan import Plan, check_model
from maneuver.dsl.parser import parse
from maneuver.params.vehicle import Vehicle, load_vehicle
from maneuver.scheduler.runner import RunOptions, Runner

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
    return Runner(plan, RunOptions(out_dir=out, noise=noise)).run()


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
