"""A study's parameter sets (docs/regression.md): every one must leave a valid vehicle, and act."""

from __future__ import annotations

from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.plan import variation as variation_m
from maneuver.params import overrides
from maneuver.params.vehicle import Vehicle
from maneuver.plan.context import Context


def varied_vehicle(c: Context, veh: Vehicle | None, variation: dict[str, float] | None) -> Vehicle | None:
    """Every parameter set of the sequence's study leaves a valid vehicle. With `variation` (one run
    of a study, from maneuver regress): the vehicle of that run."""
    seq = c.seq
    names = frozenset(p.name for p in seq.params)
    try:
        sets = variation_m.expand(seq.variations, names)
    except variation_m.VariationError as e:
        c.error(e.span, e.message, e.hint)
        return veh
    if any(variation_m.resolve(v.key, names) not in names for v in seq.variations) and veh is None:
        c.error(seq.variations[0].span, "a study varies the car's parameters: it needs a vehicle")
        return veh
    if veh is None:
        return veh
    if variation is not None:
        try:
            return overrides.apply(veh, vehicle_part(variation, names))
        except overrides.OverrideError as e:
            c.error(Span(1, 1, 1), f"{e.message} (a varied parameter of this run)", e.hint)
            return veh
    where = variation_m.spans(seq.variations, names)
    for ps in sets:
        try:
            overrides.apply(veh, vehicle_part(ps.as_dict(), names))
        except overrides.OverrideError as e:
            n = next((v.n for v in seq.variations if isinstance(v, m.Sample)), 0)
            which = f"sample {ps.sample + 1} of {n}: " if ps.sample is not None else ""
            c.error(where.get(e.key, seq.variations[0].span), which + e.message, e.hint)
            break  # one bad set is enough to see the problem
    return veh


def vehicle_part(values: dict[str, float], params: frozenset[str]) -> dict[str, float]:
    """The vehicle's parameters of a run's set (the rest are the sequence's own `param`s)."""
    return {k: v for k, v in values.items() if k not in params}


def refuse_idle_parameters(c: Context, variation: dict[str, float] | None) -> None:
    """A [physical] parameter does nothing to a road simulated from coefficients: a study of it
    would run all night to show no effect."""
    declared = [(v.key, v.span) for v in c.seq.variations] + [(k, Span(1, 1, 1)) for k in (variation or {})]
    for key, span in declared:
        try:
            full = overrides.resolve(key)
        except overrides.OverrideError:
            continue  # reported where the study is expanded
        if full.startswith("physical."):
            c.error(span, f"{key} acts only on a road load in physical form; this sequence simulates the road "
                          "from the vehicle's coefficients", "add the header line: road load physical")
            return
