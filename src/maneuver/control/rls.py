"""Classic road-load simulation in force control (IPEK XiL paper sections 2.3-2.4; docs/physics.md RLS-1).

The bench does not simulate a vehicle: it brakes the roller with the road equation's force, and
adds the inertia the rollers lack electrically, from the measured acceleration:

    F_brake = F_set(v) - F_p,cal(v) + (m_sim - m_R) a_meas + F_dyno

so that the car on the roller decelerates as on the road. a_meas is the encoder's speed
differentiated and low-pass filtered (time constant tau); the inertia term is a feedback of a
measured, delayed acceleration. With the filter's alpha = dt / (tau + dt) and the encoder a step
late, the loop a[k+2] - (1 - alpha) a[k+1] + K alpha a[k] = 0 (K = electric inertia over the
rollers' and wheels' own mass) is stable while K alpha < 1; the plan checker keeps a gain margin of
two (max_inertia_ratio).
"""

from __future__ import annotations

ACCEL_FILTER_S = 0.05
GAIN_MARGIN = 2.0


def max_inertia_ratio(dt: float) -> float:
    """RLS-1's stability limit on the electrically simulated inertia / (roller + wheel) mass, with margin."""
    return (ACCEL_FILTER_S + dt) / dt / GAIN_MARGIN


class ForceControlLaw:
    __slots__ = ("dt", "m_roller", "alpha", "v_prev", "a", "force_N", "extra_N")

    def __init__(self, dt: float, m_roller: float):
        self.dt, self.m_roller = dt, m_roller
        self.alpha = dt / (ACCEL_FILTER_S + dt)
        self.v_prev = 0.0
        self.a = 0.0
        self.force_N = 0.0
        self.extra_N = 0.0

    def reset(self, v_mps: float) -> None:
        self.v_prev = v_mps
        self.a = 0.0

    def update(self, v_fbk: float, road_sim) -> float:
        """The braking force for this control step (N, positive braking). ``road_sim`` is the
        RoadLoadSimulator that holds the set coefficients (or the physical form) and the calibration."""
        a_raw = (v_fbk - self.v_prev) / self.dt
        self.v_prev = v_fbk
        a = self.a + self.alpha * (a_raw - self.a)
        self.a = a
        if v_fbk > 0.0:
            fn = road_sim.force_fn
            road = road_sim.s0 + (road_sim.s1 + road_sim.s2 * v_fbk) * v_fbk if fn is None else fn(v_fbk)
            cal = road_sim.cal
            loss = cal[0] + (cal[1] + cal[2] * v_fbk) * v_fbk
        else:  # at rest the bench holds nothing
            road = loss = 0.0
        f = road - loss + (road_sim.m_sim - self.m_roller) * a + self.extra_N  # m_sim follows `set mass`
        self.force_N = f
        return f
