"""The virtual bench: the bench contract, the measurement chain, and what a real bench would see."""

from __future__ import annotations

import pytest

from maneuver.bench import bench_factory
from maneuver.bench.contract import Bench
from maneuver.errors import PluginNotFound
from maneuver.params.bench import load_bench, resolve_bench
from maneuver.params.vehicle import RoadLoadCoefficients
from maneuver.sim.car import CarOnRollers

from conftest import COASTDOWN_ONLY, plan_from_text, run, with_vehicle

DT = 0.01


def make_bench(sedan, kind="virtual", noise=False) -> Bench:
    params = load_bench(resolve_bench("single_roller_2wd"))
    return bench_factory(kind)(params, CarOnRollers(sedan), DT, seed=1, noise=noise)


# the contract itself, for every adapter: tests/test_bench_contract.py


def test_encoder_reports_one_step_late(sedan):
    bench = make_bench(sedan)
    bench.open()
    seen = []
    for _ in range(50):
        bench.step(5.0, 0.0)
        seen.append((bench.true_speed_mps, bench.speed_mps))
    for (true_prev, _), (_, reported) in zip(seen, seen[1:]):
        assert reported == true_prev


def test_load_cell_reads_the_car_losses_at_steady_speed(sedan):
    """Holding a speed, the machine drives roller loss + car loss; the cell shows minus that."""
    bench = make_bench(sedan)
    bench.open()
    for _ in range(3000):
        bench.step(20.0, 0.0)
    car = CarOnRollers(sedan)
    roller = load_bench(resolve_bench("single_roller_2wd")).parasitic_loss.coefficients()
    expected = -(car.loss_N(bench.speed_mps) + roller.force(bench.speed_mps))
    assert bench.load_cell_N == pytest.approx(expected, abs=0.2)


def test_force_limit_saturates(sedan):
    bench = make_bench(sedan)
    bench.open()
    bench.step(30.0, 50.0)  # an impossible jump
    assert bench.force_saturated
    assert abs(bench.load_cell_N) <= bench.info.force_limit_N + 1.0


def test_unknown_bench_lists_the_known_ones():
    with pytest.raises(PluginNotFound, match="single_roller_2wd"):
        resolve_bench("no_such_bench")
    with pytest.raises(PluginNotFound, match="virtual"):
        bench_factory("quantum")


# ---- what the bench measures -------------------------------------------------------------------
def test_noise_on_stays_within_tolerance(tmp_path):
    plan = plan_from_text(COASTDOWN_ONLY, tmp_path)
    for seed in (1, 2, 3):
        res = run(plan.__class__(**{**plan.__dict__, "seed": seed}), noise=True)
        assert res.verdict == "passed", res.reason
        worst = max(abs(b["error_pct"]) for b in res.steps[0].coastdowns[0]["bands"])
        assert worst < 1.0


def test_noise_is_really_on(tmp_path):
    plan = plan_from_text(COASTDOWN_ONLY, tmp_path)
    quiet = run(plan, noise=False).steps[0].coastdowns[0]["bands"]
    noisy = run(plan, noise=True).steps[0].coastdowns[0]["bands"]
    assert [b["t_measured_s"] for b in quiet] != [b["t_measured_s"] for b in noisy]


def test_doubled_car_losses_fail_the_coastdown_and_say_where(tmp_path, sedan):
    """The bench does not know the car's own losses: doubling them must fail the band-time rule."""
    loss = sedan.on_rollers
    doubled = RoadLoadCoefficients(f0_N=2 * loss.f0_N, f1_N_per_kmh=2 * loss.f1_N_per_kmh,
                                   f2_N_per_kmh2=2 * loss.f2_N_per_kmh2)
    plan = with_vehicle(plan_from_text(COASTDOWN_ONLY, tmp_path), sedan.model_copy(update={"on_rollers": doubled}))
    res = run(plan)
    assert res.verdict == "failed"
    step = res.steps[0]
    failed = [c for c in step.criteria if c.verdict == "failed"]
    assert failed, "the band-time rule must fail"
    low = next(c for c in failed if "at or below" in c.name)
    assert "25-15 km/h" in low.message and "%" in low.message
    bands = {f"{b['v_high_kmh']:.0f}-{b['v_low_kmh']:.0f}": b for b in step.coastdowns[0]["bands"]}
    # more loss -> the car decelerates faster -> every band is shorter than its target
    assert all(b["error_pct"] < 0 for b in bands.values())
    assert bands["25-15"]["verdict"] == "failed" and bands["25-15"]["error_pct"] < -10.0
    assert any(d["v_high_kmh"] == 25.0 for d in low.details)
