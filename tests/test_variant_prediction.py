"""The variant prediction as an experiment (the VW coastdown study): the automatic's road truth is its
physics, the bench sees of it only what stands on the rollers, and the prediction's error is an
outcome that a broken method does not reproduce."""

from __future__ import annotations

import math

import pytest

from maneuver.criteria.prediction import judge_prediction
from maneuver.model import sequence as m
from maneuver.params.vehicle import load_vehicle
from maneuver.plan import check_sequence
from maneuver.procedures import variant
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
from maneuver.sim.roadload import Coefficients

from conftest import ROOT

SEQ = ROOT / "sequences" / "variant_prediction.mnv"
AT = "../vehicles/compact_1l0_at.toml"
G = 9.80665
RHO = 101325.0 / (287.058 * 293.15)  # NBR 10312's reference air: 20 degC, 101.325 kPa
DRUM = math.sqrt(1.0 + 0.29 / 0.6096)  # the compact's tyres on the 48 in roller (PHY-5)


@pytest.fixture(scope="module")
def run():
    plan = check_sequence(SEQ)
    return plan, run_plan(plan, None, RunOptions(noise=True))


def _physics(veh):
    """The road load of a vehicle file's [physical] table, and what of it stands on the drum, written
    out from the formulas (PHY-2, 3, 5), v in km/h."""
    ph, mass = veh.physical, veh.mass.test_mass_kg

    def drive_line(v):
        return ph.drive_line_drag_N + ph.drive_line_drag_N_per_kmh * v

    def road(v):
        return 0.5 * RHO * ph.cd * ph.frontal_area_m2 * (v / 3.6) ** 2 + ph.rolling_coefficient * mass * G + drive_line(v)

    def drum(v):
        return ph.rolling_coefficient * ph.front_axle_load_share * mass * G * DRUM + drive_line(v)

    return road, drum


def _prediction(res):
    return res.steps[-1].procedures["prediction"]


def test_the_truth_is_the_automatics_physics(run):
    plan, res = run
    at = plan.cars[AT]
    road, drum = _physics(at)
    p = _prediction(res)
    assert p["truth_from"] == "physics"
    for row in p["speeds"]:
        assert row["truth_N"] == pytest.approx(road(row["speed_kmh"]), abs=1e-5)
    # the bench sees only the drum's physics: the file's hidden on-roller losses are exactly that
    for v in (30.0, 65.0, 100.0):
        assert at.on_rollers.coefficients().force_at_kmh(v) == pytest.approx(drum(v), abs=0.01)
        mt_road, mt_drum = _physics(plan.vehicle)
        assert plan.vehicle.on_rollers.coefficients().force_at_kmh(v) == pytest.approx(mt_drum(v), abs=0.01)
        assert plan.vehicle.road_load.coefficients().force_at_kmh(v) == pytest.approx(mt_road(v), abs=0.05)


def test_the_error_is_what_the_rollers_do_not_carry(run):
    """An ideal bench measures the difference of the two cars on the drum; added in NBR 10312's form
    (f1 over 30..100 km/h into f0) to the manual's road load it misses the automatic's extra air drag
    and its rear tyres' share of the 57 kg. The measured prediction is that, within 0.5 N (the AT's
    heavier driven axle on the MT's inertia setting reads its bench forces 0.1 % low; ten coastdowns'
    noise)."""
    plan, res = run
    _, drum_at = _physics(plan.cars[AT])
    _, drum_mt = _physics(plan.vehicle)
    p = _prediction(res)
    mean = 65.0

    def ideal(v):  # the drum difference is linear in v: absorbed over 30..100 km/h it is its value at 65
        return 110.0 + (drum_at(mean) - drum_mt(mean)) + 0.04 * v * v

    for row in p["speeds"]:
        v = row["speed_kmh"]
        assert row["predicted_N"] == pytest.approx(ideal(v), abs=0.5), row
    by_speed = {r["speed_kmh"]: r["difference_pct"] for r in p["speeds"]}
    assert by_speed[30.0] > 0.0 > by_speed[100.0]  # the two-term form tilts it; the air pulls it down


def test_the_check_passes_at_what_the_method_can_do(run):
    plan, res = run
    (check,) = [c for c in res.steps[-1].criteria if c.kind == "prediction"]
    assert check.verdict == "passed"
    assert check.expected_value <= 2.0  # the tolerance is the method's, not 7 %
    assert check.actual == pytest.approx(max(abs(r["difference_pct"]) for r in _prediction(res)["speeds"]))


def _rejudge(plan, res):
    step = plan.sequence.steps[-1]
    assert any(isinstance(c, m.Predict) for c in step.checks)
    results = {s.name: s for s in res.steps}
    cars = {"reference": plan.vehicle, "variant": plan.cars[AT]}
    criteria, _ = judge_prediction(step, results, cars)
    return criteria[0]


def test_the_intact_method_judged_again_passes(run):
    plan, res = run
    assert _rejudge(plan, res).verdict == "passed"


@pytest.mark.parametrize("broken", [
    pytest.param(lambda ref, var, lo, hi: Coefficients(0.0, 0.0, 0.0), id="no bench difference"),
    pytest.param(lambda ref, var, lo, hi: variant.absorb_f1(var, lo, hi).scaled(2.0)
                 - variant.absorb_f1(ref, lo, hi).scaled(2.0), id="the difference counted twice"),
    pytest.param(lambda ref, var, lo, hi: Coefficients((var - ref).f0_N, 0.0, (var - ref).f2_N_per_kmh2),
                 id="the difference's f1 dropped, not absorbed"),
])
def test_a_broken_method_fails_the_check(run, monkeypatch, broken):
    plan, res = run
    monkeypatch.setattr(variant, "bench_difference", broken)
    crit = _rejudge(plan, res)
    assert crit.verdict == "failed", crit.message
    assert crit.actual > crit.expected_value


def test_a_variant_without_physics_is_judged_against_its_file_and_says_so():
    veh = load_vehicle(ROOT / "vehicles" / "sedan_1600.toml").model_copy(update={"physical": None})
    truth, source = variant.road_truth(veh)
    assert source == "road_load"
    assert truth(80.0) == pytest.approx(veh.road_load.coefficients().force_at_kmh(80.0))
