"""The rotating mass (MASS-1): never below the parts the vehicle file models, derived from them where
the file gives none, and a smaller value refused by the checker at its line of the vehicle file."""

from __future__ import annotations

import pytest

from maneuver.errors import SourceErrors
from maneuver.params.vehicle import load_vehicle
from maneuver.plan import check_sequence

from conftest import ROOT

VEHICLES = sorted((ROOT / "vehicles").glob("*.toml"))


@pytest.mark.parametrize("path", VEHICLES, ids=lambda p: p.stem)
def test_no_shipped_vehicle_has_less_rotating_mass_than_its_parts(path):
    """And so the bench never simulates less than the test mass: m_eff - m_neutral >= M."""
    veh = load_vehicle(path)
    parts = sum(veh.rotating_parts_kg().values())
    assert veh.rotating_mass_kg >= parts - 1e-9
    assert veh.effective_mass_kg - veh.neutral_inertia_on_rollers_kg >= veh.mass.test_mass_kg - 1e-9


def test_the_electric_cars_rotating_mass_is_their_parts():
    """Neither file gives rotating_mass_kg; 3 % of M (48 kg, 63 kg) is less than what turns with the
    wheels: the driven axle, the motor through its reduction and (front drive) the rear wheels."""
    ev = load_vehicle(ROOT / "vehicles" / "ev_compact.toml")
    r2 = 0.31 ** 2
    axle, motor = 1.9 / r2, 0.05 * 9.0 ** 2 / r2
    assert ev.rotating_parts_kg() == pytest.approx({"driven axle": axle, "motor": motor, "non-driven axle": axle})
    assert ev.rotating_mass_kg == pytest.approx(2 * axle + motor)  # 81.69 kg
    assert ev.effective_mass_kg == pytest.approx(1600.0 + 81.686, abs=1e-3)
    suv = load_vehicle(ROOT / "vehicles" / "awd_suv_ev.toml")  # all four wheels in the driven inertia
    assert suv.rotating_parts_kg() == pytest.approx({"driven axle": 4.8 / 0.36 ** 2, "motor": 0.08 * 81 / 0.36 ** 2})
    assert suv.rotating_mass_kg == pytest.approx(87.037, abs=1e-3)
    # on the rollers all of it turns physically: the bench simulates exactly the test mass
    assert suv.effective_mass_kg - suv.neutral_inertia_on_rollers_kg == pytest.approx(2100.0)


def test_three_percent_stays_where_it_is_more_than_the_parts():
    sedan = load_vehicle(ROOT / "vehicles" / "sedan_1600.toml")
    assert sum(sedan.rotating_parts_kg().values()) == pytest.approx(2 * 2.0 / 0.31 ** 2)  # 41.6 kg
    assert sedan.rotating_mass_kg == pytest.approx(48.0)


def test_the_non_driven_axle_can_be_given(tmp_path):
    text = (ROOT / "vehicles" / "ev_compact.toml").read_text()
    path = tmp_path / "ev.toml"
    path.write_text(text.replace("driven_axle_inertia_kg_m2 = 1.9\n",
                                 "driven_axle_inertia_kg_m2 = 1.9\nnon_driven_axle_inertia_kg_m2 = 1.2\n"))
    veh = load_vehicle(path)
    assert veh.rotating_parts_kg()["non-driven axle"] == pytest.approx(1.2 / 0.31 ** 2)


def _ev_with_rotating_mass(tmp_path, kg: float):
    text = (ROOT / "vehicles" / "ev_compact.toml").read_text()
    marked = text.replace("test_mass_kg = 1600.0\n", f"test_mass_kg = 1600.0\nrotating_mass_kg = {kg}\n")
    assert marked != text
    path = tmp_path / "ev.toml"
    path.write_text(marked)
    line = marked.split("\n").index(f"rotating_mass_kg = {kg}") + 1
    return path, line


SEQ = 'sequence "s"\nvehicle "{veh}"\nstep a:\n    shift neutral\n    accelerate to 60 km/h\n'


def test_the_checker_refuses_less_than_the_parts_at_its_line(tmp_path):
    path, line = _ev_with_rotating_mass(tmp_path, 48.0)  # the old 3 % default, written out
    (tmp_path / "s.mnv").write_text(SEQ.format(veh="ev.toml"))
    with pytest.raises(SourceErrors) as e:
        check_sequence(tmp_path / "s.mnv")
    (err,) = e.value.errors
    text = err.render()
    assert text.startswith(f"{path}:{line}:20: error: mass.rotating_mass_kg = 48 kg is below the rotating parts")
    for figure in ("81.7 kg", "driven axle 19.8 kg", "motor 42.1 kg", "non-driven axle 19.8 kg"):
        assert figure in text
    assert "    rotating_mass_kg = 48.0\n" in text and "^~~~" in text  # the line and a caret under the value


def test_the_cars_a_change_car_puts_on_the_rollers_are_held_to_it_too(tmp_path):
    path, line = _ev_with_rotating_mass(tmp_path, 60.0)
    seq = (f'sequence "s"\nvehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\nstep a:\n    shift neutral\n'
           '    change car "ev.toml"\n')
    (tmp_path / "s.mnv").write_text(seq)
    with pytest.raises(SourceErrors) as e:
        check_sequence(tmp_path / "s.mnv")
    assert [f"{x.path}:{x.span.line}" for x in e.value.errors] == [f"{tmp_path / 'ev.toml'}:{line}"]


def test_a_rotating_mass_at_or_above_the_parts_is_taken(tmp_path):
    path, _ = _ev_with_rotating_mass(tmp_path, 90.0)
    (tmp_path / "s.mnv").write_text(SEQ.format(veh="ev.toml"))
    plan = check_sequence(tmp_path / "s.mnv")
    assert plan.vehicle.effective_mass_kg == pytest.approx(1690.0)
