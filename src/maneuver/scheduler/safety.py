"""The safety layer: the bench file's limits, watched every control step, outside any sequence.

Each watched quantity has graded thresholds (warn < hold < stop < emergency, any of them optional);
the highest one passed decides the reaction. A warning is logged once per excursion; the others end
the run with verdict "aborted": hold (keep the speed for `hold_s`, then the controlled stop), stop
(the controlled stop) or emergency (a virtual bench ramps at the emergency deceleration; a real one
is sent its own emergency stop). docs/can.md, "The safety layer".
"""

from __future__ import annotations

from maneuver.errors import RunAborted
from maneuver.params.bench import Safety
from maneuver.record.reading import Bound, all_hold

LEVELS = ("warn", "hold", "stop", "emergency")
_UNITS = {"speed_kmh": ("speed", "km/h"), "force_N": ("force", "N"), "accel_mps2": ("acceleration", "m/s^2"),
          "roller_speed_difference_kmh": ("roller speed difference", "km/h")}


class SafetyLayer:
    def __init__(self, safety: Safety, sig, bench, per_roller: bool):
        # each quantity: a signal's (attribute, scale, absolute), or how to read it
        readers = {
            "speed_kmh": ("speed_mps", 3.6, False),
            "force_N": ("force_N", 1.0, True),
            "accel_mps2": ("accel_mps2", 1.0, True),
            "roller_speed_difference_kmh": (lambda: (max(bench.speeds) - min(bench.speeds)) * 3.6)
            if per_roller else None,
        }
        self.watched = []  # (key, read, [(level, threshold)])
        # everything fine: every quantity below its lowest threshold (the runner checks the terms in
        # its hot loop, with the monitors: a signal's in C, record/reading.py Bound)
        terms = []
        for key, read in readers.items():
            limit = getattr(safety, key)
            levels = [(lv, getattr(limit, lv)) for lv in LEVELS if getattr(limit, lv) is not None]
            if not levels or read is None:
                continue
            lowest = levels[0][1]
            if isinstance(read, tuple):
                attr, scale, absolute = read
                term = Bound(sig, attr, lowest, scale, absolute)
                read = term.value
            else:
                term = (lambda r=read, x=lowest: r() <= x)
            self.watched.append((key, read, levels))
            terms.append(term)
        self.terms = tuple(terms)
        self._warned: set[str] = set()

    def ok(self) -> bool:
        """Every quantity below its lowest threshold."""
        return all_hold(self.terms)

    def rearm(self) -> None:
        """Every quantity is below its thresholds again: the next excursion warns again."""
        self._warned.clear()

    def react(self, t: float, events) -> bool:
        """Called when `ok` does not hold: log or raise the reaction of the highest threshold passed.
        -> True while a warning stands (the caller rearms once everything is fine again)."""
        for key, read, levels in self.watched:
            value = read()
            level = threshold = None
            for lv, x in levels:
                if value > x:
                    level, threshold = lv, x
            if level is None:
                self._warned.discard(key)
                continue
            if level == "warn":
                if key not in self._warned:
                    self._warned.add(key)
                    events.emit(t, "safety", level=level, quantity=key, value=round(value, 6), limit=threshold)
                continue
            events.emit(t, "safety", level=level, quantity=key, value=round(value, 6), limit=threshold)
            what, unit = _UNITS[key]
            raise RunAborted(f"safety limit: {what} {value:.1f} {unit} above {threshold:g} {unit} ({level})", t,
                             "stop" if level == "stop" else level)
        return bool(self._warned)
