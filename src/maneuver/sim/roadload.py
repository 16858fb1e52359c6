"""Road load in coefficient form, F = F0 + F1 v + F2 v^2 (docs/physics.md, eq. RL-1).

Coefficients are kept in the lab's units (N, N/(km/h), N/(km/h)^2) and converted once to SI
(v in m/s) for the hot loop.
"""

from __future__ import annotations

from dataclasses import dataclass

KMH_PER_MPS = 3.6


@dataclass(frozen=True, slots=True)
class Coefficients:
    f0_N: float
    f1_N_per_kmh: float
    f2_N_per_kmh2: float

    def si(self) -> tuple[float, float, float]:
        """(a0 N, a1 N/(m/s), a2 N/(m/s)^2) so that F = a0 + a1 v + a2 v^2 with v in m/s."""
        return (self.f0_N, self.f1_N_per_kmh * KMH_PER_MPS, self.f2_N_per_kmh2 * KMH_PER_MPS**2)

    def force_at_kmh(self, v_kmh: float) -> float:
        return self.f0_N + self.f1_N_per_kmh * v_kmh + self.f2_N_per_kmh2 * v_kmh * v_kmh

    def force(self, v_mps: float) -> float:
        return self.force_at_kmh(v_mps * KMH_PER_MPS)

    def __sub__(self, other: "Coefficients") -> "Coefficients":
        return Coefficients(self.f0_N - other.f0_N, self.f1_N_per_kmh - other.f1_N_per_kmh,
                            self.f2_N_per_kmh2 - other.f2_N_per_kmh2)

    def __add__(self, other: "Coefficients") -> "Coefficients":
        return Coefficients(self.f0_N + other.f0_N, self.f1_N_per_kmh + other.f1_N_per_kmh,
                            self.f2_N_per_kmh2 + other.f2_N_per_kmh2)

    def scaled(self, k: float) -> "Coefficients":
        return Coefficients(self.f0_N * k, self.f1_N_per_kmh * k, self.f2_N_per_kmh2 * k)

    def as_dict(self, digits: int | None = None) -> dict[str, float]:
        """The coefficients by their result.json names; rounded to `digits` decimals if given."""
        d = {"f0_N": self.f0_N, "f1_N_per_kmh": self.f1_N_per_kmh, "f2_N_per_kmh2": self.f2_N_per_kmh2}
        return d if digits is None else {k: round(v, digits) for k, v in d.items()}
