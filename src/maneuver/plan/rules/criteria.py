"""The checks of a step, one rule per criterion type (looked up in CRITERION_RULES): each needs what
it judges (a coastdown, a drive cycle, a shift manoeuvre, an earlier step) and values in its units."""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass

from maneuver.model import sequence as m
from maneuver.model.signals import METRICS
from maneuver.plan.context import Context, a
from maneuver.procedures.corrections import REFERENCES

_TARGET = {"f0": "f0_N", "f1": "f1_N_per_kmh", "f2": "f2_N_per_kmh2"}


@dataclass(frozen=True)
class StepFacts:
    """What a step's checks can judge."""

    step: m.Step
    coastdowns: list[m.Coastdown]
    kinds: frozenset[type]  # the types of its actions


def step_facts(step: m.Step) -> StepFacts:
    actions = list(m.actions(step.body))
    return StepFacts(step, [n for n in actions if isinstance(n, m.Coastdown)], frozenset(type(n) for n in actions))


def check_criterion(c: Context, chk: m.Criterion, facts: StepFacts) -> None:
    CRITERION_RULES[type(chk)](c, chk, facts)


def correct_to_reference(c: Context, chk: m.CorrectToReference, facts: StepFacts) -> None:
    if chk.reference not in REFERENCES:
        close = difflib.get_close_matches(chk.reference, list(REFERENCES), n=1, cutoff=0.4)
        c.error(chk.ref_span, f"unknown reference conditions '{chk.reference}'",
                f"did you mean '{close[0]}'?" if close else "references: " + ", ".join(REFERENCES))
    if not facts.coastdowns:
        c.error(chk.span, "'correct to reference' corrects coastdown results: the step needs a coastdown")
    if chk.k0_per_K is not None and not 0.0 <= chk.k0_per_K <= 0.05:
        c.error(chk.span, f"k0 is a rolling-resistance change per kelvin, between 0 and 0.05; got {chk.k0_per_K:g}")


def predict(c: Context, chk: m.Predict, facts: StepFacts) -> None:
    for name, span in ((chk.reference_step, chk.reference_span), (chk.variant_step, chk.variant_span)):
        if name not in c.step_car:
            c.error(span, f"no step '{name}' before this one",
                    "a prediction names two earlier steps with coastdowns: the reference and the variant")
        elif not c.step_coastdowns.get(name):
            c.error(span, f"the step '{name}' has no coastdown to predict from")
    if chk.reference_step in c.step_car and chk.variant_step in c.step_car and \
            c.step_car[chk.reference_step] is c.step_car[chk.variant_step]:
        c.error(chk.variant_span, f"the steps '{chk.reference_step}' and '{chk.variant_step}' measure the same car",
                "put the variant on the rollers with 'change car \"FILE\"' in the variant step")


def prediction_check(c: Context, chk: m.PredictionCheck, facts: StepFacts) -> None:
    if not any(isinstance(x, m.Predict) for x in facts.step.checks):
        c.error(chk.span, "check prediction needs a 'predict variant from ...' line in the same step")
    if c.dim(chk.tolerance, "ratio", "a prediction tolerance"):
        c.positive(chk.tolerance, "a prediction tolerance")
    if c.dim(chk.v_low, "speed", "the lowest speed") and c.dim(chk.v_high, "speed", "the highest speed") \
            and not 0.0 < chk.v_low.value < chk.v_high.value:
        c.error(chk.span, "the prediction is judged from a lower to a higher speed, both above zero")


def band_time(c: Context, chk: m.BandTimeCheck, facts: StepFacts) -> None:
    if not facts.coastdowns:
        c.error(chk.span, "check band_time needs a coastdown in the same step")
    if c.dim(chk.tolerance, "ratio", "a band-time tolerance"):
        c.positive(chk.tolerance, "a band-time tolerance")
    if chk.band_range is not None:
        c.dim(chk.band_range.speed, "speed", "the band's speed bound")


def coefficient(c: Context, chk: m.CoefCheck, facts: StepFacts) -> None:
    if not facts.coastdowns:
        c.error(chk.span, f"check {chk.coef} needs a coastdown in the same step")
    elif any(chk.coef not in cd.fit_terms for cd in facts.coastdowns):
        c.error(chk.span, f"{chk.coef} is not fitted by this step's coastdown ('fit f0 f2')")
    if c.dim(chk.tolerance, "ratio", "a coefficient tolerance"):
        c.positive(chk.tolerance, "a coefficient tolerance")
    if c.vehicle is not None and getattr(c.vehicle.road_load, _TARGET[chk.coef]) == 0.0:
        c.error(chk.span, f"the target's {chk.coef} is 0: a tolerance in % of it means nothing")


def trace_window(c: Context, chk: m.TraceWindowCheck, facts: StepFacts) -> None:
    if chk.kind not in ("epa", "wltp"):
        close = difflib.get_close_matches(chk.kind, ["epa", "wltp"], n=1, cutoff=0.3)
        c.error(chk.kind_span, f"unknown speed window '{chk.kind}'",
                f"did you mean '{close[0]}'?" if close else "the windows are 'epa' and 'wltp'")
    if m.DriveCycle not in facts.kinds:
        c.error(chk.span, "check trace needs a drive cycle in the same step")


def metric(c: Context, chk: m.MetricCheck, facts: StepFacts) -> None:
    info = METRICS[chk.metric.name]
    if info.source == "trace" and m.DriveCycle not in facts.kinds:
        c.error(chk.span, f"check {chk.metric.name} needs a drive cycle in the same step")
    if info.source == "shift" and m.ShiftManoeuvre not in facts.kinds:
        c.error(chk.span, f"check {chk.metric.name} needs a shift manoeuvre in the same step")
    if info.source == "trace" and chk.agg is not None:
        c.error(chk.span, f"{chk.metric.name} is one figure per drive cycle; it takes no {chk.agg}")
    _values(c, chk, chk.metric.name, info.dimension)


def signal(c: Context, chk: m.SignalCheck, facts: StepFacts) -> None:
    dim = c.signal(chk.signal)
    c.duration(chk.window.duration, "the window")
    if dim is not None:
        _values(c, chk, chk.signal.name, dim)


def _values(c: Context, chk, name: str, dim: str) -> None:
    """The value, bounds and tolerance of a signal or metric check against its dimension."""
    c.dim(chk.value, dim, f"'{name}' is {a(dim)}; the value")
    if chk.high is not None:
        c.dim(chk.high, dim, f"'{name}' is {a(dim)}; the value")
        if chk.value.dimension == chk.high.dimension and chk.value.value > chk.high.value:
            c.error(chk.span, "between A and B needs A <= B")
    if chk.tol is not None:
        if chk.tol_relative:
            c.dim(chk.tol, "ratio", "a relative tolerance ('within')")
        else:
            c.dim(chk.tol, dim, f"'{name}' is {a(dim)}; its tolerance")
        if chk.tol.value < 0:
            c.error(chk.tol.span, "a tolerance cannot be negative")


CRITERION_RULES: dict[type, Callable[[Context, object, StepFacts], None]] = {
    m.CorrectToReference: correct_to_reference,
    m.Predict: predict,
    m.PredictionCheck: prediction_check,
    m.BandTimeCheck: band_time,
    m.CoefCheck: coefficient,
    m.TraceWindowCheck: trace_window,
    m.MetricCheck: metric,
    m.SignalCheck: signal,
}
