"""The simulated coastdown against the analytic integral, and the fit against the target."""

from __future__ import annotations

import math

import numpy as np
import pytest

from maneuver.analysis import coastdown as cd
from maneuver.params.vehicle import load_vehicle
from maneuver.sim.roadload import Coefficients

from conftest import COASTDOWN_ONLY, ROOT, plan_from_text, run


def test_band_time_integral_matches_closed_form():
    # F = a + c v^2 has the closed form t = m / sqrt(a c) * (atan(v_hi k) - atan(v_lo k)), k = sqrt(c / a)
    c = Coefficients(110.0, 0.0, 0.04)
    a0, _, a2 = c.si()
    m = 1163.9
    k = math.sqrt(a2 / a0)
    for hi, lo in cd.band_edges(125 / 3.6, 15 / 3.6, 10 / 3.6):
        exact = m / math.sqrt(a0 * a2) * (math.atan(hi * k) - math.atan(lo * k))
        assert cd.band_time_exact(c, m, hi, lo) == pytest.approx(exact, rel=1e-10)


@pytest.mark.parametrize("coefs", [(142.0, -0.407, 0.0289), (100.0, 0.5, 0.0), (100.0, 0.0, 0.0),
                                   (10.0, -1.5, 0.1), (2.0, -0.8, 0.04)])
def test_band_time_closed_form_matches_adaptive_quadrature(coefs):
    """CD-2 in closed form (an atan for complex roots of F, a log for real ones, F1 alone, F0 alone)
    against scipy's adaptive quadrature; (2.0, -0.8, 0.04) has its real roots below the bands."""
    from scipy import integrate

    c, m = Coefficients(*coefs), 1648.0
    a, b, q = c.si()
    assert (q > 0 and 4 * a * q - b * b < 0) == (coefs == (2.0, -0.8, 0.04))
    for hi, lo in cd.band_edges(125 / 3.6, 25 / 3.6, 10 / 3.6):
        quad, _ = integrate.quad(lambda v: m / c.force(v), lo, hi, epsabs=1e-12, epsrel=1e-12)
        assert cd.band_time_exact(c, m, hi, lo) == pytest.approx(quad, rel=1e-13)


def test_band_edges_cover_range_with_a_short_last_band():
    edges = cd.band_edges(100 / 3.6, 30 / 3.6, 15 / 3.6)
    kmh = [(round(h * 3.6, 6), round(lo * 3.6, 6)) for h, lo in edges]
    assert kmh == [(100, 85), (85, 70), (70, 55), (55, 40), (40, 30)]


@pytest.mark.parametrize("terms", [("f0", "f1", "f2"), ("f0", "f2")])
def test_fit_recovers_coefficients_from_exact_band_times(terms):
    c = Coefficients(142.0, -0.407 if "f1" in terms else 0.0, 0.0289)
    edges = cd.band_edges(125 / 3.6, 15 / 3.6, 10 / 3.6)
    times = cd.target_band_times(c, 1648.0, edges)
    fit = cd.fit_coefficients(edges, times, 1648.0, terms).coefficients
    assert fit.f0_N == pytest.approx(c.f0_N, abs=1e-6)
    assert fit.f1_N_per_kmh == pytest.approx(c.f1_N_per_kmh, abs=1e-8)
    assert fit.f2_N_per_kmh2 == pytest.approx(c.f2_N_per_kmh2, rel=1e-8)


def test_simulated_coastdown_matches_analytic_integral(tmp_path, vehicle_path):
    """Each shipped vehicle: band times within 0.5 % of the integral, F0 within 2 N, F2 within 1 %."""
    plan = plan_from_text(COASTDOWN_ONLY, tmp_path, vehicle=vehicle_path)
    res = run(plan)
    assert res.verdict == "passed", res.reason
    veh = load_vehicle(vehicle_path)
    table = res.steps[0].coastdowns[0]
    for band in table["bands"]:
        exact = cd.band_time_exact(veh.road_load.coefficients(), veh.effective_mass_kg,
                                   band["v_high_kmh"] / 3.6, band["v_low_kmh"] / 3.6)
        assert band["t_target_s"] == pytest.approx(exact, abs=1e-6)  # result.json keeps 6 decimals
        assert abs(band["t_measured_s"] - exact) / exact < 0.005, band
    fit = table["fit"]
    assert abs(fit["f0_N"] - veh.road_load.f0_N) < 2.0
    assert fit["f2_N_per_kmh2"] == pytest.approx(veh.road_load.f2_N_per_kmh2, rel=0.01)


def test_coastdown_at_1ms_step_agrees_with_10ms(tmp_path):
    fine = run(plan_from_text(COASTDOWN_ONLY, tmp_path, timestep_s=0.001))
    coarse = run(plan_from_text(COASTDOWN_ONLY, tmp_path))
    t_fine = np.array([b["t_measured_s"] for b in fine.steps[0].coastdowns[0]["bands"]])
    t_coarse = np.array([b["t_measured_s"] for b in coarse.steps[0].coastdowns[0]["bands"]])
    assert np.max(np.abs(t_fine - t_coarse) / t_fine) < 0.002


def test_physics_substeps_agree_with_the_plain_step(tmp_path):
    """A 1 ms physics step under the 10 ms control step gives the same coastdown as 10 ms physics."""
    sub = run(plan_from_text(COASTDOWN_ONLY, tmp_path, physics_step_s=0.001))
    assert sub.plan.physics_step_s == 0.001
    plain = run(plan_from_text(COASTDOWN_ONLY, tmp_path))
    t_sub = np.array([b["t_measured_s"] for b in sub.steps[0].coastdowns[0]["bands"]])
    t_plain = np.array([b["t_measured_s"] for b in plain.steps[0].coastdowns[0]["bands"]])
    assert np.max(np.abs(t_sub - t_plain) / t_plain) < 0.002
    assert not np.array_equal(t_sub, t_plain), "the substeps really integrate something"


def test_rotating_mass_defaults_to_3_percent_of_the_test_mass():
    """The sedan's file gives no rotating_mass_kg: its effective mass is 1600 kg x 1.03 = 1648 kg."""
    sedan = load_vehicle(ROOT / "vehicles" / "sedan_1600.toml")
    assert sedan.mass.rotating_mass_kg is None
    assert sedan.effective_mass_kg == pytest.approx(1648.0)
    assert sedan.effective_mass_kg == pytest.approx(1.03 * sedan.mass.test_mass_kg)
    given = sedan.model_copy(update={"mass": sedan.mass.model_copy(update={"rotating_mass_kg": 20.0})})
    assert given.effective_mass_kg == pytest.approx(sedan.mass.test_mass_kg + 20.0)


def test_default_band_width_is_10_kmh_at_run_time(tmp_path):
    """A coastdown without `in bands of` is timed in 10 km/h bands (issue 2's default)."""
    text = COASTDOWN_ONLY.replace(" in bands of 10 km/h", "")
    assert text != COASTDOWN_ONLY
    bands = run(plan_from_text(text, tmp_path)).steps[0].coastdowns[0]["bands"]
    assert [(b["v_high_kmh"], b["v_low_kmh"]) for b in bands] == [(125.0 - 10 * i, 115.0 - 10 * i) for i in range(11)]


@pytest.mark.parametrize("physics_step_s", [None, 0.001])
def test_band_time_errors_are_the_two_discretisation_terms(tmp_path, physics_step_s):
    """docs/physics.md CD-3: at a 10 ms control step the band times come out short of the integral by
    F'/m_eff x (dt/2 + 2 h M_roll/m_eff) of the force (XIL-3's Euler step; the rollers' lead in XIL-1),
    and by nothing else to 0.002 %. A change to the road model or the drive shows here first."""
    from scipy import integrate

    plan = plan_from_text(COASTDOWN_ONLY, tmp_path, physics_step_s=physics_step_s)
    bands = run(plan).steps[0].coastdowns[0]["bands"]
    veh, c = plan.vehicle, plan.vehicle.road_load.coefficients()
    m = veh.effective_mass_kg
    k = plan.timestep_s / 2 + 2 * plan.physics_step_s * (plan.bench.roller_mass_kg + veh.neutral_inertia_on_rollers_kg) / m
    _, a1, a2 = c.si()
    for b in bands:
        hi, lo = b["v_high_kmh"] / 3.6, b["v_low_kmh"] / 3.6
        exact = cd.band_time_exact(c, m, hi, lo)
        short, _ = integrate.quad(lambda v: k * (a1 + 2 * a2 * v) / c.force(v), lo, hi)
        measured_pct = (b["t_measured_s"] - exact) / exact * 100
        assert measured_pct == pytest.approx(-short / exact * 100, abs=0.002), b
