"""Parasitic-loss calibration with unloaded rollers (roller-bench thesis section 3.2.2; docs/physics.md CAL-1..3).

Mode 1, constant braking force: the rollers coast down against an imposed force F_b, so
m_R dv/dt = -(F_b + F_p(v)); the band times give the total resisting force, F_b is known from the
load cell, and what is left is the loss curve. Mode 2, stationary points: held at a speed, the
machine's force is the loss, F_p(v_i) = -F_cell. Both end in a quadratic F_p(v), stored in a small
TOML file a later run names with `calibration "file"` (or --calibration).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydantic import Field

from maneuver.analysis.coastdown import fit_coefficients
from maneuver.errors import ConfigFileError, read_user_file
from maneuver.params import tomlfile
from maneuver.params.strict import Strict
from maneuver.params.vehicle import RoadLoadCoefficients
from maneuver.sim.roadload import KMH_PER_MPS, Coefficients


@dataclass(frozen=True, slots=True)
class Calibration:
    mode: str  # "coastdown" | "speeds"
    description: str
    coefficients: Coefficients
    points: tuple[tuple[float, float], ...]  # (speed km/h, loss N) that the fit went through
    rms_residual_N: float

    def as_dict(self) -> dict:
        return {"mode": self.mode, "description": self.description,
                **self.coefficients.as_dict(6),
                "points": [{"speed_kmh": round(v, 6), "loss_N": round(f, 6)} for v, f in self.points],
                "rms_residual_N": round(self.rms_residual_N, 6)}


def _rms(c: Coefficients, points) -> float:
    import numpy as np  # here, not at import: `maneuver check` reads calibrations but fits none

    return float(np.sqrt(np.mean([(c.force_at_kmh(v) - f) ** 2 for v, f in points]))) if points else 0.0


def from_coastdown(edges: list[tuple[float, float]], times_s: list[float], brake_force_N: float,
                   roller_mass_kg: float, description: str) -> Calibration:
    """CAL-1: fit the total force (F_b + F_p) to the band times on the roller mass, less F_b."""
    total = fit_coefficients(edges, times_s, roller_mass_kg, ("f0", "f1", "f2")).coefficients
    loss = Coefficients(total.f0_N - brake_force_N, total.f1_N_per_kmh, total.f2_N_per_kmh2)
    points = tuple((0.5 * (hi + lo) * KMH_PER_MPS, roller_mass_kg * (hi - lo) / t - brake_force_N)
                   for (hi, lo), t in zip(edges, times_s))
    return Calibration("coastdown", description, loss, points, _rms(loss, points))


def from_points(points: list[tuple[float, float]], description: str) -> Calibration:
    """CAL-2: least squares of F0 + F1 v + F2 v^2 through (speed km/h, loss N) points."""
    import numpy as np

    v = np.array([p[0] for p in points])
    f = np.array([p[1] for p in points])
    x, *_ = np.linalg.lstsq(np.stack([np.ones_like(v), v, v * v], axis=1), f, rcond=None)
    c = Coefficients(float(x[0]), float(x[1]), float(x[2]))
    return Calibration("speeds", description, c, tuple(points), _rms(c, points))


# ---- the saved calibration ---------------------------------------------------------------------
class CalibrationFile(Strict):
    bench: str = Field(min_length=1, description="the bench it was measured on (its name)")
    procedure: str = ""
    rms_residual_N: float = Field(default=0.0, ge=0.0)
    calibration: RoadLoadCoefficients


def to_toml(cal: Calibration, bench_name: str) -> str:
    c = cal.coefficients
    return (f"# Parasitic-loss calibration written by maneuver; name it with `calibration \"<this file>\"`.\n"
            f"bench = {_q(bench_name)}\nprocedure = {_q(cal.description)}\n"
            f"rms_residual_N = {cal.rms_residual_N:.6f}\n\n[calibration]\n"
            f"f0_N = {c.f0_N:.6f}\nf1_N_per_kmh = {c.f1_N_per_kmh:.8f}\nf2_N_per_kmh2 = {c.f2_N_per_kmh2:.8f}\n")


def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def load(path: str | Path, bench_name: str) -> Coefficients:
    """A saved calibration for this bench; a file from another bench is refused where it says so."""
    text = read_user_file(path, "calibration")
    data = tomlfile.loads(text, str(path), CalibrationFile, "calibration")
    if data.bench != bench_name:
        raise ConfigFileError(str(path), tomlfile.locate(text, ("bench",)),
                              f"this calibration was measured on '{data.bench}', not on '{bench_name}'",
                              "calibrate this bench, or run the sequence on the bench the file names",
                              source=text)
    return data.calibration.coefficients()
