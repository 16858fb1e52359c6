"""The road-load simulation in speed control (vehicle-in-the-loop), roller-bench thesis section 3.2.4.

Each control step the tyre force is derived from the load cell, the road-load vehicle model is
advanced, and its speed becomes the roller set point (docs/physics.md, eqs. XIL-1..XIL-3):

    F_x    = F_cell + F_p,cal(v_fbk) + m_R a_set[j]           (load cell -> tyre force; j: the
                                                               command it was read under, k-1
                                                               on a bench that steps then reads)
    a      = (F_x - F_M,set(V_mid) - F_dyno) / m_sim           (road equation; F_dyno: DRV-3;
                                                               V_mid = V[k] + a[k-1] dt / 2)
    V[k+1] = V[k] + a dt                                       (set point for the rollers)

Everything here is what a real bench knows: its calibrated loss, its roller inertia, the dyno set
coefficients and the inertia setting. Pure arithmetic, no clock and no bench object.
"""

from __future__ import annotations

from maneuver.sim.energy import RoadEnergy
from maneuver.sim.roadload import Coefficients


def tyre_force(cal: tuple[float, float, float], m_roller: float, cell_N: float, v_fbk: float,
                a_prev: float) -> float:
    """XIL-1: the tyre force from a roller's load cell, its calibrated loss and its inertia."""
    c0, c1, c2 = cal[0], cal[1], cal[2]  # (C doubles when compiled: road_sim.pxd)
    return cell_N + c0 + (c1 + c2 * v_fbk) * v_fbk + m_roller * a_prev


class RoadLoadSimulator:
    __slots__ = ("dt", "m_sim", "m_roller", "s0", "s1", "s2", "cal", "V", "a", "force_N", "extra_N", "force_fn", "m_base",
                 "energy")

    def __init__(self, set_coefficients: Coefficients, inertia_kg: float, roller_mass_kg: float,
                 calibration: Coefficients, dt: float):
        self.dt = dt
        self.m_sim = self.m_base = inertia_kg
        self.force_fn = None  # physical form: F_M,set(V) from the environment (sim/physical_load.py)
        self.m_roller = roller_mass_kg
        self.s0, self.s1, self.s2 = set_coefficients.si()
        self.cal = calibration.si()
        self.V = 0.0
        self.a = 0.0
        self.force_N = 0.0
        self.extra_N = 0.0  # an added resistance: the dyno braking the car for the driver (DRV-3)
        self.energy = RoadEnergy()  # where the simulated road's energy went (EN-3, EN-4)

    def set_added_mass(self, kg: float) -> None:
        """A heavier car (a trailer, a changed test mass): more mass for the road equation to move."""
        self.m_sim = self.m_base + kg

    def reset(self, v_mps: float, a_mps2: float = 0.0) -> None:
        self.V = v_mps
        self.a = a_mps2

    def update(self, load_cell_N: float, v_fbk: float, a_cell: float | None = None) -> float:
        """One control step; returns the new speed set point (m/s). ``self.a`` is its acceleration.
        `a_cell`: the set acceleration in force while the load cell was read, where the bench names
        it (a dyno answering at once with its latest reading); None: the last one set, ``self.a``."""
        fx = tyre_force(self.cal, self.m_roller, load_cell_N, v_fbk, self.a if a_cell is None else a_cell)
        V = self.V
        fn = self.force_fn
        # F_M at the step's middle, predicted with the last acceleration (XIL-3): taken at its
        # start, the model car would decelerate dt/2 F'(V)/m_sim faster than the road equation
        Vm = V + 0.5 * self.a * self.dt
        if Vm < 0.0:
            Vm = 0.0
        fm = self.s0 + (self.s1 + self.s2 * Vm) * Vm if fn is None else fn(Vm)
        a = (fx - fm - self.extra_N) / self.m_sim
        V0 = V
        V += a * self.dt
        if V <= 0.0:  # the model car stops; it does not roll backwards
            V = 0.0
            a = 0.0
        # EN-3: the road force's parts at the speed it was taken at (Vm); the f2 term is aerodynamic
        if fn is None:
            self.energy.add(V0, V, self.dt, fx, fm, self.s2 * Vm * Vm, 0.0, self.extra_N, self.m_sim)
        else:
            self.energy.add(V0, V, self.dt, fx, fm, fn.aero_N(Vm), fn.grade_N(), self.extra_N, self.m_sim)
        self.V = V
        self.a = a
        self.force_N = fx
        return V
