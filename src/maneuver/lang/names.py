"""The names a sequence may write where the grammar reads a NAME, a UNIT or a BENCH_NAME, from the
tables the checker and the run use themselves: signals, metrics and figures (model/signals.py),
units (units.py), shipped cycles (cycles/), shipped benches (params/bench.py), road surfaces,
rolling-resistance models and reference conditions. For completion and hover.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from maneuver import cycles, units
from maneuver.model.signals import FIGURES, METRICS, SIGNALS
from maneuver.params.bench import load_bench, shipped_benches
from maneuver.procedures.corrections import REFERENCES
from maneuver.sim.environment import ROLLING_MODELS
from maneuver.sim.tyre import SURFACES


@dataclass(frozen=True, slots=True)
class Name:
    label: str
    what: str  # "signal", "metric", "figure", "unit", "cycle", "bench", "surface", ...
    detail: str  # one line: the dimension and unit, the duration, ...
    doc: str = ""


def _dimension(dim: str) -> str:
    unit = units.DISPLAY.get(dim, "")
    return f"{dim.replace('_', ' ')}" + (f", in {unit}" if unit else " (a plain number)")


def signals() -> list[Name]:
    """Signals (live, per control step), the step's metrics and the figures of `repeat until`."""
    out = [Name(s.name, "signal", _dimension(s.dimension), s.description) for s in SIGNALS.values()]
    out += [Name(x.name, "metric", _dimension(x.dimension),
                 f"{x.description} (needs a {'drive cycle' if x.source == 'trace' else 'shift manoeuvre'} "
                 "in the step)") for x in METRICS.values()]
    out += [Name(f.name, "figure", _dimension(f.dimension), f"{f.description} (in `repeat until`)")
            for f in FIGURES.values()]
    return out


def unit_names() -> list[Name]:
    return [Name(u.name, "unit", u.dimension.replace("_", " "),
                 f"SI value = {u.factor:g} x value" + (f" + {u.offset:g}" if u.offset else ""))
            for u in units.UNITS.values()]


def cycle_names() -> list[Name]:
    out = []
    for name in cycles.SHIPPED:
        phases = cycles.phases_of(name)
        detail = "phases: " + ", ".join(phases) if phases else "no phases"
        out.append(Name(name, "cycle", f"shipped drive cycle ({detail})"))
    return out


def phase_names(cycle: str) -> list[Name]:
    return [Name(p, "phase", f"{a:g} s to {b:g} s of {cycle}") for p, (a, b) in cycles.phases_of(cycle).items()]


def bench_names() -> list[Name]:
    return [Name(name, "bench", describe_bench(name)) for name in sorted(shipped_benches())]


@lru_cache(maxsize=None)
def describe_bench(name: str) -> str:
    try:
        b = load_bench(shipped_benches()[name])
    except Exception:  # a broken bench file is the checker's to report; here it only has no description
        return "shipped bench"
    return f"{b.name} ({b.layout}, {b.kind})"


def surface_names() -> list[Name]:
    return [Name(s, "surface", f"tyre law c1 {p.c1:g}, c2 {p.c2:g}, c3 {p.c3:g}") for s, p in SURFACES.items()]


def rolling_models() -> list[Name]:
    return [Name(s, "rolling resistance model", "rolling-resistance coefficient as a function of speed")
            for s in ROLLING_MODELS]


def references() -> list[Name]:
    return [Name(r.name, "reference conditions", r.source) for r in REFERENCES.values()]


def lookup(word: str) -> Name | None:
    """What a name means wherever it stands (for hover): a signal, metric or figure first."""
    for table in (signals, cycle_names, bench_names, surface_names, references, rolling_models):
        for name in table():
            if name.label == word:
                return name
    return None
