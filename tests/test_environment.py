"""Road load in physical form: each term against its formula, and coastdowns that answer to wind,
grade, mass and a spoiler as the road would."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from maneuver.errors import SourceErrors
from maneuver.params.vehicle import load_vehicle
from maneuver.sim import environment as envm
from maneuver.sim.physical_load import PhysicalRoadLoad
from maneuver.sim.tyre import SURFACES

from conftest import ROOT, plan_from_text, run

SEDAN = ROOT / "vehicles" / "sedan_1600.toml"
ROLLER_R = 0.6096


def test_air_density_at_15_degC_and_101_325_kPa():
    assert envm.air_density(288.15, 101325.0) == pytest.approx(1.225, abs=0.0005)
    assert envm.air_density(303.15, 95000.0) == pytest.approx(95000 / (287.058 * 303.15))


@pytest.mark.parametrize("v, wind, from_deg", [(10.0, 0.0, 0.0), (30.0, 3.0, 0.0), (30.0, 3.0, 180.0),
                                              (25.0, 5.0, 60.0)])
def test_aero_force_with_the_wind_component(v, wind, from_deg):
    rho, cda = 1.2, 0.615
    head = envm.wind_along(wind, math.radians(from_deg))
    assert head == pytest.approx(wind * math.cos(math.radians(from_deg)))
    assert envm.aero_force(rho, cda, v, head) == pytest.approx(0.5 * rho * cda * (v + head) ** 2)


# VW coastdown study eqs. 8-14 as printed there, v in m/s: the test's own transcription of the formulas
SEED002_ROLLING = {
    "seed002_eq8": lambda v: 0.013 + 6.5 / 3.6 * 1e-6 * v,
    "seed002_eq9": lambda v: 0.011 + 0.01944 * (0.0223694 * v) ** 2.5,
    "seed002_eq10": lambda v: 0.09e-2 + 2e-5 * v / 3.6 + 4e-12 * (v / 3.6) ** 4,
    "seed002_eq11": lambda v: 0.01 + 2.24e-4 * v,
    "seed002_eq12": lambda v: 0.0136 + 1.44e-7 * v * v,
    "seed002_eq13": lambda v: 0.015 + 7e-6 * v * v,
    "seed002_eq14": lambda v: 0.01 * (1 + v / 576),
}


@pytest.mark.parametrize("v", [5.0, 20.0, 36.0])
@pytest.mark.parametrize("name", sorted(SEED002_ROLLING))
def test_rolling_resistance_models_of_seed_002(name, v):
    assert envm.ROLLING_MODELS[name](v) == pytest.approx(SEED002_ROLLING[name](v), rel=1e-12)


@pytest.mark.parametrize("v", [5.0, 20.0, 36.0])
def test_grade_roller_curvature_and_curve_terms(v):
    veh = load_vehicle(SEDAN)
    env = envm.Environment()
    load = PhysicalRoadLoad(veh, env, ROLLER_R)
    base = load.road_force(v)
    env.grade = 0.02
    theta = math.atan(0.02)
    m, g, f_r = 1600.0, envm.G, veh.physical.rolling_coefficient
    assert load.road_force(v) - base == pytest.approx(m * g * math.sin(theta) + f_r * m * g * (math.cos(theta) - 1))
    assert envm.roller_curvature_factor(0.31, ROLLER_R) == pytest.approx(math.sqrt(1 + 0.31 / ROLLER_R))
    est = load.car_on_rollers_estimate(v)
    assert est == pytest.approx(f_r * 0.58 * m * g * math.sqrt(1 + 0.31 / ROLLER_R) + 10.0)
    f_y = m * v**2 / 50.0
    assert envm.curve_resistance(m, v, 50.0, 90000.0) == pytest.approx(f_y * math.sin(f_y / 2 / 90000.0))
    env.grade, env.bend_radius_m = 0.0, 50.0  # the bend's term inside the road load, at this speed
    assert load.road_force(v) - base == pytest.approx(
        envm.curve_resistance(m, v, 50.0, veh.physical.cornering_stiffness_N_per_rad))


def _interpreted(module):
    """The module run from its .py source by the interpreter, whether or not it is compiled."""
    import importlib.util

    source = Path(module.__file__).with_name(module.__name__.rsplit(".", 1)[1] + ".py")
    spec = importlib.util.spec_from_file_location(module.__name__ + "_interpreted", source)
    out = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(out)
    return out


@pytest.mark.parametrize("name", sorted(SEED002_ROLLING))
def test_each_rolling_model_gives_the_same_bits_compiled_and_interpreted(name):
    """(a `**` of a double to 2.5, compiled, is a complex power: its bits differ from Python's)"""
    plain = _interpreted(envm)
    assert set(envm.ROLLING_MODELS) == set(SEED002_ROLLING) == set(envm.ROLLING_NAMES)
    speeds = np.concatenate([np.linspace(0.0, 70.0, 7001), np.linspace(0.0, 1e-3, 101)])
    compiled = [envm.ROLLING_MODELS[name](float(v)) for v in speeds]
    assert compiled == [plain.ROLLING_MODELS[name](float(v)) for v in speeds]


def test_the_road_load_follows_each_setting_of_the_environment_at_once():
    """The road model takes the environment's factors again only when a setting changed it
    (Environment.version): each setting must still act on the very next force."""
    veh = load_vehicle(SEDAN)
    env = envm.Environment()
    load = PhysicalRoadLoad(veh, env, ROLLER_R)
    v = 25.0
    seen = [load.road_force(v)]
    version = env.version
    for name, value in [("grade", 0.03), ("wind_mps", 5.0), ("temperature_K", 263.15), ("pressure_Pa", 90000.0),
                        ("cd", 0.5), ("frontal_area_m2", 3.0), ("mass_kg", 2500.0), ("trailer_kg", 700.0),
                        ("rolling", "seed002_eq9"), ("rolling", 0.02), ("bend_radius_m", 40.0)]:
        setattr(env, name, value)
        assert env.version > version, name
        version = env.version
        fresh = PhysicalRoadLoad(veh, env, ROLLER_R)  # built after the change: nothing cached before it
        assert load.road_force(v) == fresh.road_force(v), name
        assert load.car_on_rollers_estimate(v) == fresh.car_on_rollers_estimate(v), name
        assert (load.mass_kg(), load.aero_N(v), load.grade_N()) == (fresh.mass_kg(), fresh.aero_N(v), fresh.grade_N())
        assert load.road_force(v) != seen[-1], f"{name} changed nothing"
        seen.append(load.road_force(v))


def _bands(res, step=0):
    return res.steps[step].coastdowns[0]["bands"]


def _predicted_band_times(bands, force):
    veh = load_vehicle(SEDAN)
    return [integrate.quad(lambda v: veh.effective_mass_kg / force(v), b["v_low_kmh"] / 3.6,
                           b["v_high_kmh"] / 3.6)[0] for b in bands]


def _physical_truth(env):
    """What the virtual bench reproduces: the physical road, less the estimate, plus the car's truth."""
    veh = load_vehicle(SEDAN)
    load = PhysicalRoadLoad(veh, env, ROLLER_R)
    truth = veh.on_rollers.coefficients()
    return lambda v: load(v) + truth.force(v)


CD = """road load physical
step cd:
    shift neutral
    {setup}
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h in bands of 10 km/h
"""


def test_physical_coastdown_fits_the_seed_000_f2(tmp_path):
    res = run(plan_from_text(CD.format(setup="wait 1 s"), tmp_path, vehicle=SEDAN))
    fit = res.steps[0].coastdowns[0]["fit"]
    assert fit["f2_N_per_kmh2"] == pytest.approx(0.0289, rel=0.03)
    measured = [b["t_measured_s"] for b in _bands(res)]
    assert np.allclose(measured, _predicted_band_times(_bands(res), _physical_truth(envm.Environment())), rtol=0.003)


@pytest.mark.parametrize("setup, env_change", [
    ("set wind 3 m/s from 0 deg", {"wind_mps": 3.0}),
    ("set wind 3 m/s from 180 deg", {"wind_mps": 3.0, "wind_from_rad": math.pi}),
    ("set grade 2 %", {"grade": 0.02}),
    ("set temperature 35 degC", {"temperature_K": 308.15}),
    ("set cd 0.25", {"cd": 0.25}),
])
def test_coastdown_answers_as_the_formula_predicts(tmp_path, setup, env_change):
    res = run(plan_from_text(CD.format(setup=setup), tmp_path, vehicle=SEDAN))
    env = envm.Environment()
    for k, v in env_change.items():
        setattr(env, k, v)
    measured = [b["t_measured_s"] for b in _bands(res)]
    assert np.allclose(measured, _predicted_band_times(_bands(res), _physical_truth(env)), rtol=0.003)


def test_head_wind_raises_and_tail_wind_lowers_every_band_resistance(tmp_path):
    still = run(plan_from_text(CD.format(setup="wait 1 s"), tmp_path, vehicle=SEDAN))
    head = run(plan_from_text(CD.format(setup="set wind 3 m/s from 0 deg"), tmp_path, vehicle=SEDAN))
    tail = run(plan_from_text(CD.format(setup="set wind 3 m/s from 180 deg"), tmp_path, vehicle=SEDAN))
    veh = load_vehicle(SEDAN)
    rho_cda = envm.air_density(293.15, 101325.0) * 0.3 * 2.05
    for bs, bh, bt in zip(_bands(still), _bands(head), _bands(tail)):
        dv = (bs["v_high_kmh"] - bs["v_low_kmh"]) / 3.6
        force = [veh.effective_mass_kg * dv / b["t_measured_s"] for b in (bs, bh, bt)]
        assert force[1] > force[0] > force[2]
        # the formula: 1/2 rho Cd A ((v + w)^2 - v^2) = 1/2 rho Cd A (2 v w + w^2), at the band's speeds
        v_mid = (bs["v_high_kmh"] + bs["v_low_kmh"]) / 2 / 3.6
        assert force[1] - force[0] == pytest.approx(0.5 * rho_cda * (2 * v_mid * 3 + 9), rel=0.03)
        assert force[0] - force[2] == pytest.approx(0.5 * rho_cda * (2 * v_mid * 3 - 9), rel=0.03)


def test_mass_and_trailer_change_the_inertia(tmp_path):
    base = run(plan_from_text(CD.format(setup="wait 1 s"), tmp_path, vehicle=SEDAN))
    heavy = run(plan_from_text(CD.format(setup="set trailer 400 kg"), tmp_path, vehicle=SEDAN))
    # more mass: more rolling resistance too, but the inertia dominates: every band is longer
    assert all(h["t_measured_s"] > b["t_measured_s"] for b, h in zip(_bands(base), _bands(heavy)))


def test_when_deploys_a_spoiler_below_80_kmh(tmp_path):
    base = run(plan_from_text(CD.format(setup="wait 1 s"), tmp_path, vehicle=SEDAN))
    text = CD.replace("    coastdown", "    when speed < 80 km/h then set cd 0.5\n    coastdown").format(setup="wait 1 s")
    spoiler = run(plan_from_text(text, tmp_path, vehicle=SEDAN))
    for b, s in zip(_bands(base), _bands(spoiler)):
        if b["v_low_kmh"] >= 80:
            assert s["t_measured_s"] == pytest.approx(b["t_measured_s"], rel=1e-9)
        elif b["v_high_kmh"] <= 80:
            assert s["t_measured_s"] < b["t_measured_s"] * 0.97


@pytest.mark.parametrize("text, message", [
    ("step s:\n    set wind 3 m/s\n", "'set wind' changes the physical road load: the sequence needs 'road load physical'"),
    ("road load physical\nstep s:\n    set surface left ice, right dry_asphalt\n",
     "'set surface' needs a bench with independent left and right rollers (a 4x4 bench)"),
    ("road load physical\nstep s:\n    set grade 50 %\n", "the grade 50 % lies outside its physical range"),
    ("road load physical\nstep s:\n    set wind 3 kg\n", "the wind must be a speed"),
])
def test_settings_are_checked(tmp_path, text, message):
    with pytest.raises(SourceErrors) as e:
        plan_from_text(text, tmp_path, vehicle=SEDAN)
    assert message in e.value.render()


def test_physical_road_load_needs_the_physical_table(tmp_path):
    with pytest.raises(SourceErrors) as e:
        plan_from_text("road load physical\nstep s:\n    wait 1 s\n", tmp_path, vehicle=ROOT / "vehicles" / "van_3300.toml")
    assert "has no [physical] table" in e.value.render()


# ---- the tyre law of the roller-bench thesis -----------------------------------------------------------------------
@pytest.mark.parametrize("name", [n for n, s in SURFACES.items() if s.c3 > 0])
def test_friction_peak_lies_where_the_law_predicts(name):
    """The argmax of the code's own law (Surface.mu at v = 0 and Fz = 0, where the c4 and c5 factors
    are 1) lies at ln(c1 c2 / c3) / c2, the peak issue 4 names."""
    surf = SURFACES[name]
    slips = np.linspace(0.001, 1.0, 200001)
    mu = np.array([surf.mu(s, 0.0, 0.0) for s in slips])
    predicted = math.log(surf.c1 * surf.c2 / surf.c3) / surf.c2
    assert slips[mu.argmax()] == pytest.approx(predicted, abs=1e-4)
    assert surf.peak_slip() == pytest.approx(predicted)
    if name in ("dry_asphalt", "wet_asphalt"):
        assert 0.1 <= surf.peak_slip() <= 0.3


def test_ice_never_exceeds_0_1():
    ice = SURFACES["ice"]
    assert max(ice.mu(s, v, 4000.0) for s in np.linspace(0, 1, 1001) for v in (1.0, 10.0, 30.0)) <= 0.1


def test_road_profile_changes_the_grade_with_the_distance(tmp_path):
    prof = tmp_path / "hill.csv"
    prof.write_text("distance_m,grade_pct\n0,0\n400,4\n800,1\n")
    text = (f'road load physical\nstep s:\n    shift neutral\n    accelerate to 100 km/h\n    set road profile "{prof}"\n'
            "    coast until speed < 30 km/h timeout 5 min\n")
    res = run(plan_from_text(text, tmp_path, vehicle=SEDAN), out=tmp_path / "o")
    assert res.verdict == "passed"
    import json
    events = [json.loads(x) for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    rows = [e for e in events if e["event"] == "road_profile"]
    assert [e["row"] for e in rows] == [0, 1, 2]
    data = np.array([[float(v) for v in r.split(",")[:6]] for r in
                     (tmp_path / "o" / "recording.csv").read_text().splitlines()[1:]])
    t_hill = rows[1]["t_s"]
    t_down = rows[2]["t_s"]
    accel = data[:, 5]
    # just before and just after the foot of the hill (the speed has hardly changed)
    before = accel[(data[:, 0] > t_hill - 1.0) & (data[:, 0] < t_hill - 0.2)].mean()
    on_hill = accel[(data[:, 0] > t_hill + 0.2) & (data[:, 0] < t_hill + 1.0)].mean()
    assert t_down > t_hill + 2
    # 4 % uphill adds about g sin(atan 0.04) = 0.39 m/s^2 of deceleration
    assert before - on_hill == pytest.approx(envm.G * math.sin(math.atan(0.04)), rel=0.15)


def test_road_profile_with_bends_needs_a_4x4_bench(tmp_path):
    prof = tmp_path / "bends.csv"
    prof.write_text("distance_m,bend_radius_m\n0,0\n100,50\n")
    with pytest.raises(SourceErrors) as e:
        plan_from_text(f'road load physical\nstep s:\n    set road profile "{prof}"\n', tmp_path, vehicle=SEDAN)
    assert "a road profile with bends needs a 4x4 bench" in e.value.render()


def test_tyre_model_and_raw_surface_coefficients(tmp_path):
    base = run(plan_from_text(CD.format(setup="wait 1 s"), tmp_path, vehicle=SEDAN))
    softer = run(plan_from_text(CD.format(setup="set rolling_resistance 0.012"), tmp_path, vehicle=SEDAN))
    env = envm.Environment()
    env.rolling = 0.012
    measured = [b["t_measured_s"] for b in _bands(softer)]
    assert np.allclose(measured, _predicted_band_times(_bands(softer), _physical_truth(env)), rtol=0.003)
    assert all(s["t_measured_s"] < b["t_measured_s"] for b, s in zip(_bands(base), _bands(softer)))
    model = run(plan_from_text(CD.format(setup="set rolling_resistance seed002_eq13"), tmp_path, vehicle=SEDAN))
    env.rolling = "seed002_eq13"
    measured = [b["t_measured_s"] for b in _bands(model)]
    assert np.allclose(measured, _predicted_band_times(_bands(model), _physical_truth(env)), rtol=0.003)


def test_raw_tyre_coefficients_on_a_4x4(tmp_path):
    text = ("road load physical\nbench awd_4x4\nstep s:\n    set surface left c1 0.1 c2 100 c3 0.0, right dry_asphalt\n"
            "    shift auto\n    accelerate to 20 km/h at 3 m/s^2 timeout 30 s\n    check max slip.front_left > 0.2\n")
    res = run(plan_from_text(text, tmp_path, vehicle=ROOT / "vehicles" / "awd_suv_ev.toml"))
    assert res.verdict == "passed", [c.message for c in res.steps[0].criteria]


def test_raw_surface_c5_without_c4_and_readable_set_events(tmp_path):
    """c5 given alone is c5 (c4 keeps its default), and events.jsonl writes each setting as the
    sequence does, never a Python repr of the parser's values."""
    import json

    from maneuver.report.sinks import close_sinks, open_sinks
    from maneuver.scheduler.runner import Runner
    from maneuver.sim.tyre import Surface

    text = ("road load physical\nbench awd_4x4\nstep s:\n    set surface rear c1 1.0 c2 25 c3 0.4 c5 0.0002\n"
            "    set rolling_resistance seed002_eq13\n    set brake rear_left 10 %\n    wait 1 s\n")
    plan = plan_from_text(text, tmp_path, vehicle=ROOT / "vehicles" / "awd_suv_ev.toml")
    runner = Runner(plan)
    (tmp_path / "o").mkdir()
    sinks = open_sinks(plan, tmp_path / "o")
    assert runner.run(sinks).verdict == "passed"
    close_sinks(sinks)
    rear = runner.world.env.surface[2]
    assert (rear.c1, rear.c2, rear.c3) == (1.0, 25.0, 0.4)
    assert (rear.c4_s_per_m, rear.c5_per_kN2) == (Surface(1.0, 1.0, 0.0).c4_s_per_m, 0.0002)
    events = [json.loads(x) for x in (tmp_path / "o" / "events.jsonl").read_text().splitlines()]
    assert [e["text"] for e in events if e["event"] == "set"] == [
        "surface rear c1 1.0 c2 25 c3 0.4 c5 0.0002", "rolling_resistance seed002_eq13", "brake rear_left 10 %"]


def test_road_effects_sequence_shifts_the_band_times_each_way():
    """sequences/road_effects.mnv, whose checks cannot compare one step with another: against still
    air a head wind shortens every band (more resistance), a tail wind lengthens it, the 2 % grade
    shortens it most; the fit moves f1 by the wind's 1/2 rho Cd A 2 w and f0 by m g sin(atan 0.02)."""
    from maneuver.plan import check_sequence
    from maneuver.scheduler.runner import RunOptions, Runner

    res = Runner(check_sequence(ROOT / "sequences" / "road_effects.mnv"), RunOptions(noise=False)).run()
    assert res.verdict == "passed"
    by_step = {s.name: s.coastdowns[0] for s in res.steps}
    still, head, tail, up = (by_step[n] for n in ("still_air", "head_wind", "tail_wind", "uphill"))
    for bs, bh, bt, bu in zip(still["bands"], head["bands"], tail["bands"], up["bands"]):
        assert bu["t_measured_s"] < bh["t_measured_s"] < bs["t_measured_s"] < bt["t_measured_s"], bs["v_high_kmh"]
    veh = load_vehicle(SEDAN)
    rho_cda = envm.air_density(293.15, 101325.0) * veh.physical.cd * veh.physical.frontal_area_m2
    df1 = 0.5 * rho_cda * 2 * 3.0 / 3.6  # N per km/h of a 3 m/s wind
    assert head["fit"]["f1_N_per_kmh"] - still["fit"]["f1_N_per_kmh"] == pytest.approx(df1, rel=0.03)
    assert still["fit"]["f1_N_per_kmh"] - tail["fit"]["f1_N_per_kmh"] == pytest.approx(df1, rel=0.03)
    grade_N = veh.mass.test_mass_kg * envm.G * math.sin(math.atan(0.02))
    assert up["fit"]["f0_N"] - still["fit"]["f0_N"] == pytest.approx(grade_N, rel=0.02)


def test_an_environment_copies_and_a_bad_rolling_name_never_leaves_stale_forces():
    """(review of the cache: a take cut short by a bad name left the old factors in place; a copy,
    deepcopy or pickle of an Environment failed; another environment object put in place was not seen)"""
    import copy
    import pickle

    veh = load_vehicle(SEDAN)
    env = envm.Environment()
    load = PhysicalRoadLoad(veh, env, ROLLER_R)
    env.grade = 0.1
    sloped = load.road_force(20.0)
    for twin in (copy.copy(env), copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert twin.grade == 0.1 and PhysicalRoadLoad(veh, twin, ROLLER_R).road_force(20.0) == sloped
        twin.grade = 0.0
        assert PhysicalRoadLoad(veh, twin, ROLLER_R).road_force(20.0) < sloped
    flat = envm.Environment()
    while flat.version < env.version:  # the same version number: the object is what counts
        flat.trailer_kg = 0.0
    load.env = flat
    assert load.road_force(20.0) == PhysicalRoadLoad(veh, flat, ROLLER_R).road_force(20.0) < sloped
    load.env = env
    env.rolling = "seed002_eq99"
    for _ in range(2):  # every time, not only the first
        with pytest.raises(KeyError, match="seed002_eq99"):
            load.road_force(20.0)
    env.rolling = None
    assert load.road_force(20.0) == sloped


@pytest.mark.parametrize("law, column", [("c1 1 c2 20 c3 0.4 c4 -200", 43), ("c1 1 c2 20 c3 0.4 c5 -1", 43)])
def test_a_tyre_law_that_grows_with_speed_or_load_is_refused(tmp_path, law, column):
    """A negative c4 or c5 makes TY-1 grow without bound (exp(-c4 s v)): the compiled law gave inf and
    NaN where the interpreted one raised, so the checker refuses it at its value."""
    text = f"road load physical\nbench awd_4x4\nstep s:\n    set surface rear {law}\n    wait 1 s\n"
    with pytest.raises(SourceErrors) as info:
        plan_from_text(text, tmp_path, vehicle=ROOT / "vehicles" / "awd_suv_ev.toml")
    [err] = info.value.errors
    name = law.split()[-2]
    assert (err.span.line, err.span.column) == (4, column)
    assert f"the tyre law needs {name} >= 0" in err.message
