"""TEMPORARY: the old string-keyed SetEnv effects, until the typed settings (maneuver/settings) land."""

from __future__ import annotations

from maneuver.errors import Span
from maneuver.sim.tyre import Surface

_WHEELS = {"all": (0, 1, 2, 3), "left": (0, 2), "right": (1, 3), "front": (0, 1), "rear": (2, 3),
           "front_left": (0,), "front_right": (1,), "rear_left": (2,), "rear_right": (3,)}


def apply(node, t) -> None:
    env, what, vals = t.env, node.what, node.values
    if what == "wind":
        env.wind_mps = vals[0].value
        env.wind_from_rad = vals[1].value if vals[1] is not None else 0.0
    elif what == "bend":
        env.bend_radius_m, env.bend_left = vals[0].value, vals[1] == "left"
    elif what == "straight":
        env.bend_radius_m = 0.0
    elif what == "surface":
        for wheels, name, _ in vals:
            if isinstance(name, tuple):
                c1, c2, c3, c4, c5 = (x.value if x is not None else None for x in name[1:])
                given = (("c4_s_per_m", c4), ("c5_per_kN2", c5))
                name = Surface(c1, c2, c3, **{k: x for k, x in given if x is not None})
            for i in _WHEELS[wheels]:
                env.surface[i] = name
    elif what == "rolling_resistance":
        x = vals[0]
        env.rolling = x.value if hasattr(x, "value") else x
    elif what == "road_profile":
        t.follow_road_profile(t.load_road_profile(vals[0]))
    elif what == "control":
        t.set_road_control(vals[0] == "force")
    elif what == "brake":
        t.hold_brakes(_WHEELS[vals[1]], vals[0].value)
    elif what in ("grade", "temperature", "pressure", "cd", "frontal_area", "mass", "trailer"):
        attr = {"temperature": "temperature_K", "pressure": "pressure_Pa", "trailer": "trailer_kg",
                "mass": "mass_kg"}.get(what, what)
        setattr(env, attr, vals[0].value)
    if what in ("mass", "trailer"):
        m0 = t.test_mass_kg
        t.added_mass((env.mass_kg if env.mass_kg is not None else m0) - m0 + env.trailer_kg)


def text(node) -> str:
    what, values = node.what, node.values
    if what == "road_profile":
        return f'road profile "{values[0]}"'
    if what == "wind" and values[1] is not None:
        return f"wind {values[0].text} from {values[1].text}"
    if what == "brake":
        return f"brake {values[1]} {values[0].text}"
    parts = [what]
    for v in values:
        if v is None or isinstance(v, Span):
            continue
        if isinstance(v, tuple):
            wheels, name = v[0], v[1]
            if isinstance(name, tuple):
                name = " ".join(f"c{k} {q.text}" for k, q in enumerate(name[1:], start=1) if q is not None)
            parts.append(f"{wheels} {name}")
        else:
            parts.append(getattr(v, "text", str(v)))
    return " ".join(parts)
