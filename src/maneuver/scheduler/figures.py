"""The figures a `repeat until` judges, recomputed whenever a coastdown of the step completes.

Attributes named in model.signals.FIGURES; a figure that cannot be computed yet is infinite, so
no `<=` on it can hold (a precision needs four runs).
"""

from __future__ import annotations

import math

from maneuver.analysis import coastdown as cd
from maneuver.criteria.coastdown import evaluate
from maneuver.procedures import road_load_setting as rls
from maneuver.procedures.statistics import precision_pct


class Figures:
    __slots__ = ("precision", "force_error_N", "band_error", "bands_outside", "coastdowns", "fit",
                 "band_forces")

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.precision = math.inf
        self.force_error_N = math.inf
        self.band_error = math.inf
        self.bands_outside = -1  # none judged yet
        self.coastdowns = 0
        self.fit = None
        self.band_forces: list[dict] = []

    def update(self, records, rule: cd.ToleranceRule, target, mass_kg: float) -> None:
        """From the step's coastdown records so far: the last one's bands and forces, and the
        precision over those measured on the present setting (superseded ones left out)."""
        self.coastdowns = len(records)
        last = records[-1]
        tt, self.fit = evaluate(last, target, mass_kg)
        bands = cd.judge_bands(last.edges, last.band_times_s, tt, rule)
        errs = [abs(b.error_pct) / 100.0 if b.error_pct is not None else math.inf for b in bands]
        self.band_error = max(errs) if errs else math.inf
        self.bands_outside = sum(b.verdict in ("failed", "missing") for b in bands)
        self.band_forces = rls.band_forces(last.edges, last.band_times_s, tt, mass_kg)
        self.force_error_N = rls.force_error_N(self.band_forces)
        current = [r for r in records if not r.superseded]
        n_bands = min(len(r.edges) for r in current)
        worst = None
        for j in range(n_bands):
            times = [r.band_times_s[j] for r in current if r.band_times_s[j] is not None]
            p = precision_pct(times)
            if p is None:
                worst = None
                break
            worst = p if worst is None else max(worst, p)
        self.precision = math.inf if worst is None else worst / 100.0

    def as_dict(self) -> dict:
        def r(x):
            return None if x is None or not math.isfinite(x) else round(x, 6)

        return {"coastdowns": self.coastdowns, "band_error_pct": r(self.band_error * 100.0),
                "bands_outside": self.bands_outside, "force_error_N": r(self.force_error_N),
                "precision_pct": r(self.precision * 100.0)}
