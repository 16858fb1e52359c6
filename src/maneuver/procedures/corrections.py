"""Coastdown results corrected to reference conditions (docs/physics.md COR-1..COR-4).

GTR 15's form: F* = ((f0 - w1 - K1) + f1 v)(1 + K0 (T - 20 degC)) + K2 f2 v^2, with
K2 = (T / 293 K)(100 kPa / p), the air-density ratio (293 K as GTR 15 prints it, not 293.15 K). The
rolling terms scale with the tyres' temperature sensitivity K0 (8.6e-3 per K, the regulation's
default); the aerodynamic term with air density. The wind correction w1 is zero on a bench (no wind).
K1 = f0 (1 - TM / m_av) corrects a road test run at a mean mass m_av other than the test mass TM; the
bench's coastdown runs at the test mass, so K1 = 0. The reference sets differ in T_ref and p_ref.

The VW coastdown study also turns A + B v + C v^2 into the two-term NBR 10312 form f0 + f2 v^2 by
keeping C and absorbing B into A over the coastdown's speed range (COR-3).
"""

from __future__ import annotations

from dataclasses import dataclass

from maneuver.sim.roadload import Coefficients

K0_GTR15_PER_K = 8.6e-3


@dataclass(frozen=True, slots=True)
class Reference:
    name: str
    temperature_K: float  # the rolling terms' reference, T - T_ref in K0 (T - 20 degC)
    pressure_Pa: float
    source: str
    density_temperature_K: float  # K2's T_ref: GTR 15 prints 293 K


REFERENCES = {
    "gtr15": Reference("gtr15", 293.15, 100000.0, "UN GTR 15 (WLTP): 20 degC, 100 kPa; K2 with 293 K", 293.0),
    "nbr10312": Reference("nbr10312", 293.15, 101325.0, "ABNT NBR 10312: 20 degC, 101.325 kPa", 293.15),
    "j2263": Reference("j2263", 293.15, 98210.0, "SAE J2263: 20 degC, 98.21 kPa", 293.15),
}


def to_reference(c: Coefficients, temperature_K: float, pressure_Pa: float, ref: Reference,
                 k0_per_K: float = K0_GTR15_PER_K) -> Coefficients:
    """COR-1, COR-2: coefficients measured at (T, p) as they would be at the reference conditions."""
    k_roll = 1.0 + k0_per_K * (temperature_K - ref.temperature_K)
    k2 = (temperature_K / ref.density_temperature_K) * (ref.pressure_Pa / pressure_Pa)
    return Coefficients(c.f0_N * k_roll, c.f1_N_per_kmh * k_roll, c.f2_N_per_kmh2 * k2)


def two_term_equivalent(c: Coefficients, v_low_kmh: float, v_high_kmh: float) -> Coefficients:
    """COR-4: the f0 + f2 v^2 closest to A + B v + C v^2 over a uniform speed range (least squares
    with both terms free, as a two-term coastdown fit frees them); what such a fit is judged against."""
    def moment(k: int) -> float:  # mean of v^k over the range
        return (v_high_kmh ** (k + 1) - v_low_kmh ** (k + 1)) / ((k + 1) * (v_high_kmh - v_low_kmh))

    m0, m1, m2, m3, m4 = (moment(k) for k in range(5))
    det = m0 * m4 - m2 * m2
    b = c.f1_N_per_kmh
    da = b * (m1 * m4 - m2 * m3) / det
    dc = b * (m0 * m3 - m2 * m1) / det
    return Coefficients(c.f0_N + da, 0.0, c.f2_N_per_kmh2 + dc)


def absorb_f1(c: Coefficients, v_low_kmh: float, v_high_kmh: float) -> Coefficients:
    """COR-3: keep f2, move f1 into f0 by least squares over a uniform speed range: f0 + f1 v_mean."""
    return Coefficients(c.f0_N + c.f1_N_per_kmh * 0.5 * (v_low_kmh + v_high_kmh), 0.0, c.f2_N_per_kmh2)
