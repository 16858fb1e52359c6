"""Tyre-road friction against slip, roller-bench thesis section 2.3.2 (docs/physics.md TY-1):

    mu(s) = (c1 (1 - exp(-c2 s)) - c3 s) exp(-c4 s v) (1 - c5 Fz^2)

c1..c3 per surface as tabulated for this law (Burckhardt's coefficients: c1 0.05 on ice to 1.37 on dry
cobblestone, c2 306 to 6.46, c3 0 to 0.67); c4 0.002-0.004 s/m, c5 about 0.00015 kN^-2 (roller-bench thesis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from maneuver.sim import friction


@dataclass(frozen=True, slots=True)
class Surface:
    c1: float
    c2: float
    c3: float
    c4_s_per_m: float = 0.003
    c5_per_kN2: float = 0.00015

    def mu(self, slip: float, v: float = 0.0, fz_N: float = 0.0) -> float:
        return friction.mu(self.c1, self.c2, self.c3, self.c4_s_per_m, self.c5_per_kN2, slip, v, fz_N)

    def coefficients(self) -> tuple[float, float, float, float, float]:
        """c1..c5, as sim/friction.py takes them."""
        return self.c1, self.c2, self.c3, self.c4_s_per_m, self.c5_per_kN2

    def peak_slip(self) -> float | None:
        """Where d mu / ds = 0 (c4 = c5 = 0): s* = ln(c1 c2 / c3) / c2; none when c3 = 0."""
        if self.c3 <= 0.0:
            return None
        return math.log(self.c1 * self.c2 / self.c3) / self.c2


SURFACES: dict[str, Surface] = {
    "dry_asphalt": Surface(1.2801, 23.990, 0.5200),
    "wet_asphalt": Surface(0.8570, 33.822, 0.3470),
    "dry_cobblestone": Surface(1.3713, 6.4565, 0.6691),
    "wet_cobblestone": Surface(0.4004, 33.708, 0.1204),
    "snow": Surface(0.1946, 94.129, 0.0646),
    "ice": Surface(0.0500, 306.39, 0.0000),
}
