"""How close the coastdown's measured band times come to the analytic integral.

    python benchmarks/band_times.py [--vehicle STEM ...]

One coastdown from 125 to 15 km/h, noise off, on the virtual single-axle bench in speed control, at
the default steps (10 ms control, 1 ms physics), with the plant at 10 ms too, and at 1 ms for both.
Each band time is compared with CD-2's integral of m_eff dv / F_target(v) (docs/physics.md, "CD-3:
how exact"), and set beside the two discretisation terms that made the car decelerate faster than
the road equation before the road model took its force at the step's middle and the physics step
became 1 ms by default: a share of the road-load force

    epsilon(v) = F'(v) / m_eff x (dt / 2  +  2 h M_roll / m_eff)

the first from XIL-3's explicit Euler step at the control step dt (the road model's force taken at
the start of the step: now at its middle, so this term is gone), the second from the inertia term of
XIL-1: the drive's integral action, comparing the newest set point with the encoder one physics step
h late, makes the rollers (and the wheels on them, M_roll = m_R + m_neutral) run 2 h ahead of the
road model, so their inertial force is that of a deceleration 2 h later, which is smaller (a tenth
at the 1 ms physics step of the 10 ms one). A band time was short by the integral of
m_eff epsilon(v) / F(v) dv over the band. The crossings are interpolated linearly between control
steps; that is bounded by dt^2 F' / (8 m_eff) per crossing, below 1e-6 % of a band.
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from scipy import integrate

from maneuver.analysis import coastdown as cd
from maneuver.dsl.parser import parse
from maneuver.plan import check_model
from maneuver.scheduler.runner import RunOptions
from maneuver.session import run_plan

ROOT = Path(__file__).resolve().parent.parent
SEQ = """sequence "band times against the integral"
vehicle "{vehicle}"
step cd:
    shift neutral
    accelerate to 130 km/h
    hold 130 km/h for 2 s
    coastdown from 125 km/h to 15 km/h in bands of 10 km/h
"""
STEPS = (("10 ms control, 1 ms physics (default)", 0.01, None),
         ("10 ms control, 10 ms physics", 0.01, 0.01),
         ("1 ms control, 1 ms physics", 0.001, None))


def coastdown(vehicle: Path, dt: float, h: float | None):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "band_times.mnv"
        text = SEQ.format(vehicle=vehicle)
        plan = check_model(parse(text, path), timestep_s=dt, physics_step_s=h)
        res = run_plan(plan, None, RunOptions(noise=False))
    return plan, res.steps[0].coastdowns[0]["bands"]


def predicted_pct(plan, hi: float, lo: float) -> tuple[float, float]:
    """-> the two terms' band-time errors in %: XIL-3's former Euler step, the rollers' lead."""
    veh, c = plan.vehicle, plan.vehicle.road_load.coefficients()
    m = veh.effective_mass_kg
    m_roll = plan.bench.roller_mass_kg + veh.neutral_inertia_on_rollers_kg
    a0, a1, a2 = c.si()

    def share(k: float) -> float:  # epsilon = k F' / m: dt = -integral of m epsilon / F dv = -integral of k F' / F dv
        num, _ = integrate.quad(lambda v: k * (a1 + 2 * a2 * v) / c.force(v), lo, hi, epsabs=1e-14)
        return -100.0 * num / cd.band_time_exact(c, m, hi, lo)

    dt, h = plan.timestep_s, plan.physics_step_s
    return share(dt / 2.0), share(2.0 * h * m_roll / m)


def report(vehicle: Path) -> None:
    print(f"\n## {vehicle.stem}")
    for label, dt, h in STEPS:
        plan, bands = coastdown(vehicle, dt, h)
        c, m = plan.vehicle.road_load.coefficients(), plan.vehicle.effective_mass_kg
        print(f"\n{label}")
        print("| band km/h | measured - integral % | former Euler step term % | lead term % |")
        print("|---|---|---|---|")
        worst = 0.0
        for b in bands:
            hi, lo = b["v_high_kmh"] / 3.6, b["v_low_kmh"] / 3.6
            exact = cd.band_time_exact(c, m, hi, lo)
            err = (b["t_measured_s"] - exact) / exact * 100.0
            euler, lead = predicted_pct(plan, hi, lo)
            worst = max(worst, abs(err))
            print(f"| {b['v_high_kmh']:.0f}-{b['v_low_kmh']:.0f} | {err:+.4f} | {euler:+.4f} | {lead:+.4f} |")
        print(f"worst |measured - integral| {worst:.4f} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle", nargs="*", default=["sedan_1600"], help="shipped vehicles' stems")
    a = ap.parse_args()
    for stem in a.vehicle:
        report(ROOT / "vehicles" / f"{stem}.toml")


if __name__ == "__main__":
    main()
