"""The sequence's monitors and the limits no sequence can remove (the bench's speed limit, the safety
layer of the bench file), watched every control step.

In the hot loop only `oks` is looked at (record/reading.py all_hold): one term each, holding while
everything is fine (a limit or a monitor's comparison decided in C, a compound condition its closure).
The first one that does not hold sends the runner here to find out which monitor or limit is violated
and to react (scheduler/safety.py for the graded limits).
"""

from __future__ import annotations

from maneuver.errors import RunAborted
from maneuver.record.reading import Bound, MaxBound
from maneuver.record.results import MonitorRecord
from maneuver.scheduler.conditions import compile_condition, describe
from maneuver.scheduler.safety import SafetyLayer


class _Watch:
    __slots__ = ("record", "ok", "stops", "violating")

    def __init__(self, record: MonitorRecord, ok):
        self.record, self.ok = record, ok
        self.stops = record.reaction == "stop"
        self.violating = False


class Monitors:
    def __init__(self, plan, sig, bench, events, per_roller: bool):
        self.sig, self.bench, self.events = sig, bench, events
        self.per_roller = per_roller
        self.records = [MonitorRecord(describe(mon.condition), mon.reaction, mon.span.line)
                        for mon in plan.sequence.monitors]
        self._watches = [_Watch(rec, compile_condition(mon.condition, sig))
                         for rec, mon in zip(self.records, plan.sequence.monitors)]
        # the bench's own speed limit is a monitor the sequence cannot remove
        self.v_limit = v_limit = bench.info.speed_limit_mps
        limit = MaxBound(bench, "speeds", v_limit) if per_roller else Bound(sig, "speed_mps", v_limit)
        self.safety = SafetyLayer(plan.bench.safety, sig, bench, per_roller)
        # everything fine: each of these holds (in this order)
        self.oks = (limit, *self.safety.terms, *[w.ok for w in self._watches])
        self.violating = False  # a monitor or a warning stands: rearm once everything is fine again

    def all_fine(self) -> None:
        """Every term holds again: the next excursion of each counts and warns again."""
        if self.violating:
            for w in self._watches:
                w.violating = False
            self.safety.rearm()
            self.violating = False

    def find_violations(self, t: float, speed: float, stopping: bool) -> None:
        """Something does not hold: raise the limit's or the monitor's reaction, or log it."""
        if self.per_roller:  # on a per-wheel bench the fastest roller counts, not the car
            speed = max(speed, *self.bench.speeds)
        if speed > self.v_limit and not stopping:
            raise RunAborted(f"bench speed limit: speed {speed * 3.6:.1f} km/h above "
                             f"{self.v_limit * 3.6:.0f} km/h", t)
        if not stopping and not self.safety.ok() and self.safety.react(t, self.events):
            self.violating = True  # a warning stands: rearm once everything is fine again
        for w in self._watches:
            if not w.ok():
                self._violated(w, t, stopping)
            elif w.violating:
                w.violating = False

    def _violated(self, w: _Watch, t: float, stopping: bool) -> None:
        self.violating = True
        if w.violating:
            return
        w.violating = True
        rec = w.record
        rec.triggered += 1
        if rec.first_time_s is None:
            rec.first_time_s = round(t, 6)
        self.events.emit(t, "monitor", condition=rec.text, reaction=rec.reaction)
        if w.stops and not stopping:
            raise RunAborted(f"monitor: {rec.text} no longer holds at t = {t:.2f} s", t)
