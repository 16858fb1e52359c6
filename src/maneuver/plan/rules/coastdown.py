"""`coastdown from V1 to V2 [in bands of W] [fit ...]`: downwards, reachable, in neutral."""

from __future__ import annotations

from maneuver.model import sequence as m
from maneuver.plan.context import Context


def coastdown(c: Context, node: m.Coastdown) -> None:
    c.timeout(node.timeout)
    c.coastdown_seen = True
    veh = c.car
    if veh is not None and veh.powertrain is not None and c.gear != "neutral":
        c.error(node.span, "a coastdown is made in neutral, but the car is in gear here",
                "put 'shift neutral' before the coastdown")
    ok1 = c.dim(node.v_start, "speed", "the coastdown start speed V1")
    ok2 = c.dim(node.v_end, "speed", "the coastdown end speed V2")
    if ok1:
        c.speed_ok(node.v_start, "the coastdown start speed V1")
    if ok1 and ok2:
        _speeds(c, node)
    if node.band_width is not None and c.dim(node.band_width, "speed", "the band width"):
        c.positive(node.band_width, "the band width")
        if ok1 and ok2 and node.band_width.value > node.v_start.value - node.v_end.value + 1e-9:
            c.error(node.band_width.span, f"bands of {node.band_width.text} are wider than the whole "
                                          f"coastdown from {node.v_start.text} to {node.v_end.text}")
    if "f0" not in node.fit_terms or "f2" not in node.fit_terms or len(set(node.fit_terms)) != len(node.fit_terms):
        c.error(node.span, "the fit takes 'fit f0 f1 f2' or 'fit f0 f2'")
    c.last_speed = node.v_end


def _speeds(c: Context, node: m.Coastdown) -> None:
    """V2 below V1, above zero, and the car brought to V1 at least before."""
    if node.v_end.value >= node.v_start.value:
        c.error(node.v_end.span, f"a coastdown runs downwards: V2 ({node.v_end.text}) must be below "
                                 f"V1 ({node.v_start.text})")
    elif node.v_end.value <= 0.0:
        c.error(node.v_end.span, "the coastdown end speed V2 must be above 0")
    prev = c.last_speed
    if prev is not None and prev.dimension == "speed" and prev.value < node.v_start.value:
        c.error(node.v_start.span, f"the coastdown starts at {node.v_start.text} but the car is only "
                                   f"brought to {prev.text} before it",
                "accelerate above V1 first, e.g. 'accelerate to 130 km/h'")
