"""The settings of `set` statements (and of `when ... then set`), one class each: its model node,
its check (`check(ctx)`, for maneuver.plan), its effect on a run (`apply(target)`) and its text.

To add a setting: a grammar alternative `-> set_<what>` (dsl/mnv.lark), a transformer method of
that name (dsl/transformer.py), and a class here, entered in SETTINGS.
"""

from __future__ import annotations

from maneuver.settings.base import WHEEL_GROUPS, CheckContext, Setting, SettingTarget
from maneuver.settings.control import ControlMode
from maneuver.settings.road import Bend, RoadProfileFile, RoadSurface, Straight, SurfacePart, TyreLaw, Wind
from maneuver.settings.scalar import Cd, FrontalArea, Grade, Mass, Pressure, Temperature, Trailer
from maneuver.settings.vehicle import Brake, RollingResistance

#: `what` (as events.jsonl names it) -> the setting's class
SETTINGS: dict[str, type[Setting]] = {cls.what: cls for cls in (
    Wind, Grade, Bend, Straight, Temperature, Pressure, RoadSurface, Cd, FrontalArea, Mass, Trailer,
    RollingResistance, Brake, RoadProfileFile, ControlMode)}

__all__ = ["SETTINGS", "WHEEL_GROUPS", "CheckContext", "Setting", "SettingTarget", "SurfacePart", "TyreLaw",
           "Wind", "Grade", "Bend", "Straight", "Temperature", "Pressure", "RoadSurface", "Cd", "FrontalArea", "Mass",
           "Trailer", "RollingResistance", "Brake", "RoadProfileFile", "ControlMode"]
