"""Issue 17 item 2: where the energy went, for every run and every step (docs/physics.md EN-1..EN-4).

Each ledger closes to its driving energy within the stated residual on a coastdown, a drive cycle and
a 4x4 run; the steps add up to the run; the recording carries the same figures as channels; and an
independent computation from the recorded speed (a trapezoid over the samples) finds the same
aerodynamic and inertial energy as the ledger summed at every control step.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from maneuver.plan import check_sequence
from maneuver.report.recording import read_recording
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan
from maneuver.sim.energy import PLANT, ROAD, plant_residual, road_residual

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles"
RESIDUAL_PCT = 0.01  # docs/physics.md EN-2, EN-4: the stated closure, % of the ledger's turnover
UDDS = f'sequence "UDDS transient"\nvehicle "{VEH / "compact_1l0_mt.toml"}"\n' + """
step warm:
    shift auto
    hold 30 km/h for 20 s
step udds:
    drive cycle UDDS phase transient
"""


def _run(out: Path, seq: Path) -> dict:
    run_plan(check_sequence(seq), out, RunOptions())
    return json.loads((out / "result.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[Path, dict]]:
    d = tmp_path_factory.mktemp("energy")
    (d / "udds.mnv").write_text(UDDS)
    out = {}
    for name, seq in (("coastdown", ROOT / "sequences" / "coastdown.mnv"), ("udds", d / "udds.mnv"),
                      ("mu_split", ROOT / "sequences" / "mu_split.mnv")):
        out[name] = (d / name, _run(d / name, seq))
    return out


def _close(ledger: dict, keys, residual) -> float:
    """-> the residual recomputed from the components (kJ), after checking the stated one."""
    e = {k: ledger[f"{k}_kJ"] for k in keys}
    e["residual"] = 0.0
    r = residual(e)
    assert r == pytest.approx(ledger["residual_kJ"], abs=2e-6)
    turnover = sum(abs(v) for k, v in e.items() if k != "residual")
    if turnover == 0.0:  # a step without a simulated road (motoring): nothing to place
        assert r == 0.0 and ledger["residual_pct"] == 0.0
        return r
    assert 100 * abs(r) / turnover <= RESIDUAL_PCT and ledger["residual_pct"] <= RESIDUAL_PCT, ledger
    return r


@pytest.mark.parametrize("name", ["coastdown", "udds", "mu_split"])
def test_every_ledger_of_every_run_and_step_closes_within_the_stated_residual(runs, name):
    _, r = runs[name]
    parts = [r["energy"]] + [s["energy"] for s in r["steps"] if s.get("energy")]
    assert len(parts) == 1 + len(r["steps"])
    for e in parts:
        _close(e["plant"], PLANT, plant_residual)
        if e["road"] is not None:
            _close(e["road"], ROAD, road_residual)


def test_what_each_run_spends_its_energy_on(runs):
    cd = runs["coastdown"][1]["energy"]
    assert cd["plant"]["tractive_kJ"] == 0.0  # in neutral the powertrain does no work
    assert cd["plant"]["rollers_kJ"] > 0 and cd["road"]["aerodynamic_kJ"] > 0 and cd["road"]["inertial_kJ"] < 0
    udds = runs["udds"][1]["energy"]
    assert udds["plant"]["tractive_kJ"] > 0 and udds["plant"]["robot_brake_kJ"] > 0  # it drives and brakes
    assert udds["plant"]["rollers_kJ"] < 0  # the rollers absorb what the simulated road takes
    mu = runs["mu_split"][1]["energy"]
    assert mu["plant"]["tractive_kJ"] > 0 and mu["road"] is None  # the per-wheel road keeps no ledger yet


@pytest.mark.parametrize("name", ["coastdown", "udds"])
def test_the_steps_add_up_to_the_recorded_totals_at_the_last_step_s_end(runs, name):
    """The run's ledger also holds the controlled stop after the last step; the recording's
    cumulative channels at the last step's end hold the steps alone."""
    out, r = runs[name]
    header, data = read_recording(out / "recording.csv")
    end = r["steps"][-1]["end_s"]  # between two recorded rows: interpolated
    at_end = {h: np.interp(end, data[:, 0], data[:, i]) for i, h in enumerate(header)}
    for ledger, keys in (("plant", PLANT), ("road", ROAD)):
        for k in keys:
            total = sum(s["energy"][ledger][f"{k}_kJ"] for s in r["steps"])
            assert total == pytest.approx(at_end[f"energy_{k}_kJ"], abs=0.02), (ledger, k)  # 10 Hz rows


def test_the_recording_carries_the_ledgers_as_channels(runs):
    for name in ("coastdown", "udds", "mu_split"):
        out, r = runs[name]
        header, data = read_recording(out / "recording.csv")
        last = dict(zip(header, data[-1]))
        for k in PLANT:
            assert last[f"energy_{k}_kJ"] == pytest.approx(r["energy"]["plant"][f"{k}_kJ"], abs=0.02), (name, k)
        if r["energy"]["road"] is not None:
            assert last["energy_aerodynamic_kJ"] == pytest.approx(r["energy"]["road"]["aerodynamic_kJ"], abs=0.002)
        else:
            assert "energy_aerodynamic_kJ" not in header


def test_an_independent_trapezoid_over_the_recorded_speed_finds_the_same_aero_and_inertial_energy(runs):
    """The coastdown's simulated road: its speed is the roller set point (set_speed_kmh), recorded at
    10 Hz. Its aerodynamic energy is the integral of F2 V^3 over the time the road was simulated (each
    coastdown, from the recorded row before its start), by trapezoid; its kinetic change is
    1/2 m_sim (V_end^2 - V_start^2) per coastdown, with the bench's inertia setting as m_sim."""
    from maneuver.scheduler.world import build_world

    out, r = runs["coastdown"]
    m_sim = build_world(check_sequence(ROOT / "sequences" / "coastdown.mnv"), False).road.m_sim
    header, data = read_recording(out / "recording.csv")
    col = {h: i for i, h in enumerate(header)}
    t, V = data[:, col["time_s"]], data[:, col["set_speed_kmh"]] / 3.6
    f2 = r["vehicle"]["dyno_set"]["f2_N_per_kmh2"] * 3.6 ** 2
    step = r["steps"][1]
    aero = kinetic = 0.0
    for c in step["coastdowns"]:
        first = np.searchsorted(t, c["start_s"] + 1e-9) - 1  # the row before the road takes over
        last = np.searchsorted(t, c["end_s"] + 1e-9)
        tk, Vk = t[first:last], V[first:last]
        aero += np.trapezoid(f2 * Vk ** 3, tk)
        kinetic += 0.5 * m_sim * (Vk[-1] ** 2 - Vk[0] ** 2)
    road = step["energy"]["road"]
    assert aero / 1000 == pytest.approx(road["aerodynamic_kJ"], rel=2e-3)
    assert kinetic / 1000 == pytest.approx(road["inertial_kJ"], rel=2e-3)
