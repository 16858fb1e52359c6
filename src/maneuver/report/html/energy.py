"""report.html's energy section: where the run's and each step's energy went, by component, with
each ledger's residual (result.json `energy`, docs/physics.md EN-1..EN-4)."""

from __future__ import annotations

from maneuver.report.html.markup import _e, _table

# (key, what a reader calls it) in the order the ledger closes: what drives, then what takes
_PLANT = [("tractive", "powertrain at the tyres (tractive)"), ("rollers", "rollers' machines (work on the car)"),
          ("robot_brake", "service brakes (robot)"), ("car_on_rollers", "car's own loss on the rollers (tyres, drive line)"),
          ("bench_parasitic", "bench parasitic loss"), ("kinetic", "kinetic change of what turns")]
_ROAD = [("tyre", "tyre force (measured) x simulated speed"), ("aerodynamic", "aerodynamic"), ("rolling", "rolling"),
         ("grade", "grade"), ("bench_brake", "dyno braking for the driver"), ("inertial", "inertial (kinetic change)")]


def _zero(x: float) -> float:
    """No '-0.000' for a residual of a few joules' millionths."""
    return 0.0 if abs(x) < 5e-4 else x


def _ledger(title: str, parts: list[tuple[str, dict | None]], rows: list[tuple[str, str]]) -> str:
    shown = [(name, e) for name, e in parts if e is not None]
    if not shown:
        return ""
    body = [[_e(label)] + [f"{e[key + '_kJ']:.1f}" for _, e in shown] for key, label in rows]
    body.append(["<b>residual</b> (% of the turnover)"]
                + [f"{_zero(e['residual_kJ']):.3f} ({e['residual_pct']:.2g} %)" for _, e in shown])
    return f"<h4>{_e(title)}, kJ</h4>" + _table(["component"] + [name for name, _ in shown], body, cls="key energy")


def energy_section(result: dict) -> str:
    """One table per ledger, the run first, then every step that ran."""
    run = result.get("energy")
    if not run:
        return ""
    steps = [(s["name"], s.get("energy") or {}) for s in result["steps"] if s.get("energy")]
    out = ["<h2>Where the energy went</h2><p>Two ledgers, each closing to its driving energy within the residual "
           "shown (docs/physics.md EN-1..EN-4). The plant: the car on the rollers, summed at every physics step "
           "(tractive + rollers = brakes + losses + kinetic change). The simulated road: what the tyre force the "
           "bench measured did against the road the bench simulates. The run includes the controlled stop "
           "after its last step.</p>"]
    out.append(_ledger("The car on the rollers", [("run", run.get("plant"))] + [(n, e.get("plant")) for n, e in steps],
                       _PLANT))
    out.append(_ledger("The simulated road", [("run", run.get("road"))] + [(n, e.get("road")) for n, e in steps],
                       _ROAD))
    return "".join(out)
