"""Four wheels on the road: normal loads, wheel paths in a bend, slip and tyre force per wheel, and
the rotation of each virtual wheel (docs/physics.md, WH-1..WH-5). Pure physics.

Wheel order everywhere: front left, front right, rear left, rear right.
"""

from __future__ import annotations

from maneuver.sim import friction
from maneuver.sim.environment import G
from maneuver.sim.friction import V_MIN_SLIP
from maneuver.sim.tyre import SURFACES

_V_MIN, _G = V_MIN_SLIP, G  # the same, C doubles when compiled (wheels.pxd): read every physics step


def normal_loads(m: float, share_front: float, a_x: float, a_y_left: float, h: float, wheelbase: float,
                 track: float) -> tuple[float, float, float, float]:
    """WH-1: static split, longitudinal transfer m a_x h / L off the front axle (roller-bench thesis §3.1.1),
    lateral transfer m a_y h / t onto the outer side, shared equally between the axles."""
    fz_front = m * _G * share_front - m * a_x * h / wheelbase
    fz_rear = m * _G * (1.0 - share_front) + m * a_x * h / wheelbase
    lat = 0.5 * m * a_y_left * h / track  # a bend to the left loads the right wheels
    return (max(0.0, 0.5 * fz_front - lat), max(0.0, 0.5 * fz_front + lat), max(0.0, 0.5 * fz_rear - lat),
            max(0.0, 0.5 * fz_rear + lat))


def path_speeds(v: float, radius: float, left: bool, track: float) -> tuple[float, float, float, float]:
    """WH-2: in a bend of radius R (at the car's centre) the inner wheels run on R - t/2 and the
    outer on R + t/2, so their speeds are v (R -+ t/2) / R; straight ahead all run at v."""
    if radius <= 0.0:
        return (v, v, v, v)
    inner, outer = v * (radius - 0.5 * track) / radius, v * (radius + 0.5 * track) / radius
    if left:  # the left wheels (front left, rear left) inside
        return (inner, outer, inner, outer)
    return (outer, inner, outer, inner)


def slip(wheel_speed: float, path_speed: float) -> float:
    """WH-3: s = (w r - v) / v, positive when the wheel drives, taken against at least V_MIN_SLIP."""
    return (wheel_speed - path_speed) / max(abs(path_speed), _V_MIN)


def surface_law(surface):
    """The Surface of a preset's name, or the Surface given (raw coefficients)."""
    return SURFACES[surface] if isinstance(surface, str) else surface


def tyre_force(surface, s: float, v: float, fz: float) -> tuple[float, float]:
    """WH-4: F = mu(s) Fz, and dF/d(w r) for the implicit wheel update. `surface`: a preset's name
    or a Surface with raw coefficients."""
    return friction.force_and_slope(*surface_law(surface).coefficients(), s, v, fz)
