"""Physical quantities: unit names -> SI floats at parse time, and SI -> display units.

Every quantity in a sequence is converted to SI once, when it is parsed; the rest of the program
only sees SI floats (m/s, s, N, kg, K, Pa, rad, m, and plain fractions for %).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Unit:
    name: str
    dimension: str
    factor: float  # SI value = factor * value + offset
    offset: float = 0.0

    def to_si(self, value: float) -> float:
        return value * self.factor + self.offset

    def from_si(self, value: float) -> float:
        return (value - self.offset) / self.factor


KMH = 1.0 / 3.6
MPH = 0.44704

_UNITS = [
    Unit("km/h", "speed", KMH),
    Unit("kph", "speed", KMH),
    Unit("mph", "speed", MPH),
    Unit("m/s", "speed", 1.0),
    Unit("m/s^2", "acceleration", 1.0),
    Unit("m/s^3", "jerk", 1.0),
    Unit("rpm", "rotational_speed", 1.0),
    Unit("g", "acceleration", 9.80665),
    Unit("ms", "time", 1e-3),
    Unit("s", "time", 1.0),
    Unit("min", "time", 60.0),
    Unit("h", "time", 3600.0),
    Unit("Hz", "frequency", 1.0),
    Unit("N", "force", 1.0),
    Unit("kN", "force", 1000.0),
    Unit("kg", "mass", 1.0),
    Unit("t", "mass", 1000.0),
    Unit("%", "ratio", 0.01),
    Unit("deg", "angle", 3.141592653589793 / 180.0),
    Unit("rad", "angle", 1.0),
    Unit("degC", "temperature", 1.0, 273.15),
    Unit("K", "temperature", 1.0),
    Unit("kPa", "pressure", 1000.0),
    Unit("Pa", "pressure", 1.0),
    Unit("hPa", "pressure", 100.0),
    Unit("bar", "pressure", 1e5),
    Unit("m", "length", 1.0),
    Unit("m^2", "area", 1.0),
    Unit("km", "length", 1000.0),
    # road-load coefficients in the lab's units (F1 in N/(km/h), F2 in N/(km/h)^2)
    Unit("N/kmh", "force_per_speed", 3.6),
    Unit("N/kph", "force_per_speed", 3.6),
    Unit("N/kmh^2", "force_per_speed2", 12.96),
    Unit("N/kph^2", "force_per_speed2", 12.96),
]

UNITS: dict[str, Unit] = {u.name: u for u in _UNITS}

#: the unit each dimension is shown in by default (reports, messages)
DISPLAY: dict[str, str] = {
    "speed": "km/h",
    "acceleration": "m/s^2",
    "jerk": "m/s^3",
    "rotational_speed": "rpm",
    "time": "s",
    "frequency": "Hz",
    "force": "N",
    "mass": "kg",
    "ratio": "%",
    "angle": "deg",
    "temperature": "degC",
    "pressure": "kPa",
    "length": "m",
    "area": "m^2",
    "force_per_speed": "N/kmh",
    "force_per_speed2": "N/kmh^2",
    "count": "",
}

DIMENSION_EXAMPLES: dict[str, str] = {
    "speed": "km/h, mph, m/s",
    "acceleration": "m/s^2",
    "jerk": "m/s^3",
    "rotational_speed": "rpm",
    "count": "a plain number",
    "time": "s, min, h",
    "frequency": "Hz",
    "force": "N, kN",
    "mass": "kg",
    "ratio": "%",
    "angle": "deg",
    "temperature": "degC",
    "pressure": "kPa",
    "length": "m",
    "area": "m^2",
    "force_per_speed": "N/kmh",
    "force_per_speed2": "N/kmh^2",
}


def lookup(name: str) -> Unit | None:
    return UNITS.get(name)


def suggest(name: str) -> str | None:
    """The closest known unit name, for a did-you-mean hint."""
    lowered = {u.lower(): u for u in UNITS}
    if name.lower() in lowered:
        return lowered[name.lower()]
    close = difflib.get_close_matches(name, list(UNITS), n=1, cutoff=0.5)
    return close[0] if close else None


def to_display(value_si: float, dimension: str) -> tuple[float, str]:
    unit_name = DISPLAY.get(dimension, "")
    unit = UNITS.get(unit_name)
    return (unit.from_si(value_si) if unit else value_si), unit_name


def fmt(value_si: float, dimension: str, digits: int = 4) -> str:
    value, unit = to_display(value_si, dimension)
    text = f"{value:.{digits}g}"
    return f"{text} {unit}".strip()
