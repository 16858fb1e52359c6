"""Where the energy went: two ledgers, each closing to its own driving energy (docs/physics.md EN-1..EN-4).

The plant's ledger (EN-1, EN-2), summed at every physics step of a virtual bench: the powertrain's
work at the tyres and the rollers' machines' work go into the service brakes, the car's own losses
on the rollers (tyres on the drum and drive line), the bench's parasitic loss and the kinetic energy
of everything that turns. Each force is multiplied by the step's mean speed (v0 + v1) / 2, so the
inertial term is exactly the kinetic change of the step and the ledger closes to rounding, except
where a wheel is held at rest (its residual is stated).

The simulated road's ledger (EN-3, EN-4), summed at every control step of the road model: the
tyre force the bench measures does work against the simulated aerodynamic drag, rolling resistance
and grade, the dyno's braking for the driver and the simulated car's kinetic energy.

A ledger is a plain accumulator, updated by one call per step, read as totals (`totals`) and as a
difference between two moments (`since`), which is a step's energy. FASTSim's energy audit (NREL:
its SimDrive's `energy_audit_error`, warned about beyond `sim_params.energy_audit_error_tol`) is the
model: every joule of tractive energy is placed, and what is not is stated.
"""

from __future__ import annotations

from maneuver.model.signals import ENERGY_PLANT as PLANT
from maneuver.model.signals import ENERGY_ROAD as ROAD


class PlantEnergy:
    """EN-1, EN-2: the energy of the car on a virtual bench's rollers, J, summed per physics step.

    The bench adds a control period's sums at once (`bench/virtual.py`: the compiled physics steps
    keep them in local doubles); the losses arrive split into the car's own and the bench's."""

    __slots__ = PLANT

    def __init__(self) -> None:
        self.tractive = self.rollers = self.robot_brake = self.car_on_rollers = self.bench_parasitic = 0.0
        self.kinetic = 0.0

    def totals(self) -> dict[str, float]:
        out = {k: getattr(self, k) for k in PLANT}
        out["residual"] = plant_residual(out)
        return out


def plant_residual(e: dict[str, float]) -> float:
    """EN-2: what drives less what takes; zero but for rounding and a wheel held at rest."""
    return e["tractive"] + e["rollers"] - e["robot_brake"] - e["car_on_rollers"] - e["bench_parasitic"] - e["kinetic"]


class RoadEnergy:
    """EN-3, EN-4: the simulated road's energy, per control step of the road model."""

    __slots__ = ROAD

    def __init__(self) -> None:
        self.tyre = self.aerodynamic = self.rolling = self.grade = self.bench_brake = self.inertial = 0.0

    def add(self, V0: float, V1: float, dt: float, tyre_N: float, road_N: float, aero_N: float, grade_N: float,
            extra_N: float, m_sim_kg: float) -> None:
        """One control step: the tyre force, the road's resistance at the step's start speed V0 with
        its aerodynamic and grade parts (the rest is rolling: tyres, drive line, a bend), the dyno's
        braking, the simulated mass; V1 the speed the step ends at."""
        w = 0.5 * (V0 + V1) * dt
        self.tyre += tyre_N * w
        self.bench_brake += extra_N * w
        self.inertial += 0.5 * m_sim_kg * (V1 * V1 - V0 * V0)
        self.aerodynamic += aero_N * w
        self.grade += grade_N * w
        self.rolling += (road_N - aero_N - grade_N) * w

    def totals(self) -> dict[str, float]:
        out = {k: getattr(self, k) for k in ROAD}
        out["residual"] = road_residual(out)
        return out


def road_residual(e: dict[str, float]) -> float:
    """EN-4: the tyre's work less what the simulated road took."""
    return e["tyre"] - e["aerodynamic"] - e["rolling"] - e["grade"] - e["bench_brake"] - e["inertial"]


def as_kJ(totals: dict[str, float]) -> dict[str, float]:
    """result.json's form: each component in kJ (`tractive_kJ`), rounded to the millijoule, and the
    residual as a share of the ledger's turnover (the sum of its components' magnitudes)."""
    out = {f"{k}_kJ": round(v / 1000.0, 6) + 0.0 for k, v in totals.items()}
    turnover = sum(abs(v) for k, v in totals.items() if k != "residual")
    out["residual_pct"] = round(100.0 * abs(totals["residual"]) / turnover, 6) if turnover > 1e-9 else 0.0
    return out


def energy_dict(plant: dict[str, float] | None, road: dict[str, float] | None) -> dict | None:
    """result.json's `energy` of a run or a step: the ledgers that were kept (a real bench keeps no
    plant ledger: its physics is not modelled), in kJ."""
    if plant is None and road is None:
        return None
    return {"plant": None if plant is None else as_kJ(plant), "road": None if road is None else as_kJ(road)}


def since(now: dict[str, float], then: dict[str, float] | None) -> dict[str, float]:
    """A step's energy: the totals at its end less those at its start (the residual too)."""
    return dict(now) if then is None else {k: now[k] - then.get(k, 0.0) for k in now}


__all__ = ["PLANT", "ROAD", "PlantEnergy", "RoadEnergy", "as_kJ", "energy_dict", "plant_residual",
           "road_residual", "since"]
