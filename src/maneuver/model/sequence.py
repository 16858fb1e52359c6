"""A typed, frozen description of a sequence. It names vehicles and benches; it never holds one.

All quantities are SI floats (see maneuver.units); every node keeps the Span it came from so the
checker and the runner can point at the source.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from maneuver.errors import Span
from maneuver.model.reuse import Argument, Call, Formal, Param, ParamRef, Procedure, Use  # noqa: F401 (re-exported)


@dataclass(frozen=True, slots=True)
class Quantity:
    value: float  # SI
    dimension: str
    text: str  # as written, for messages
    span: Span


# ---- conditions ---------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class SignalRef:
    """A signal, its absolute value, or the difference or ratio of two signals."""

    name: str
    absolute: bool
    span: Span
    op: str | None = None  # "-" | "/"
    other: "SignalRef | None" = None

    def label(self) -> str:
        own = f"abs({self.name})" if self.absolute else self.name
        return f"{own} {self.op} {self.other.label()}" if self.op else own


@dataclass(frozen=True, slots=True)
class Compare:
    signal: SignalRef
    op: str  # one of < <= > >=
    value: Quantity
    span: Span


@dataclass(frozen=True, slots=True)
class Between:
    signal: SignalRef
    low: Quantity
    high: Quantity
    span: Span


@dataclass(frozen=True, slots=True)
class AllOf:
    terms: tuple["Condition", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class AnyOf:
    terms: tuple["Condition", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Not:
    term: "Condition"
    span: Span


@dataclass(frozen=True, slots=True)
class InTolerance:
    """`band_time within tolerance`: every band of the last coastdown inside the step's band rule."""

    span: Span


Condition = Compare | Between | AllOf | AnyOf | Not | InTolerance


# ---- actions ------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Accelerate:
    speed: Quantity
    rate: Quantity | None
    timeout: Quantity | None
    span: Span
    until: "Condition | None" = None  # ends the statement early when it holds


@dataclass(frozen=True, slots=True)
class Hold:
    speed: Quantity
    duration: Quantity
    timeout: Quantity | None
    span: Span
    until: "Condition | None" = None  # ends the statement early when it holds


@dataclass(frozen=True, slots=True)
class ShiftNeutral:
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class ShiftGear:
    gear: int
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class Coast:
    until: Condition
    timeout: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class Coastdown:
    v_start: Quantity
    v_end: Quantity
    band_width: Quantity | None
    fit_terms: tuple[str, ...]  # ("f0", "f1", "f2") or ("f0", "f2")
    timeout: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class Wait:
    duration: Quantity
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class ShiftAuto:
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class DriveCycle:
    cycle: str  # a shipped cycle's name, or a file path
    is_file: bool
    phase: str | None
    repeat: int
    timeout: Quantity | None
    span: Span
    cycle_span: Span


@dataclass(frozen=True, slots=True)
class ShiftManoeuvre:
    """One shift under set conditions: reach `speed` in `gear_from`, apply `pedal`, shift to `gear_to`."""

    gear_from: int
    gear_to: int
    speed: Quantity  # a speed, or an engine speed (rpm) in gear_from: the start speed follows (DRV-4)
    pedal: Quantity
    timeout: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class DecelerateWith:
    means: str  # "dyno" | "brakes"
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class SetEnv:
    """`set SETTING`: part of the environment or a vehicle parameter, from here on."""

    setting: object  # a maneuver.settings.Setting (wind, grade, surface, ...): its check and its effect
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class WhenSet:
    """From here to the end of the step: the first time the condition holds, apply the setting."""

    condition: "Condition"
    setting: object  # as in SetEnv; its span is the whole `when` statement's
    span: Span
    timeout: None = None


# ---- bench procedures (docs/procedures.md) ------------------------------------------------------
@dataclass(frozen=True, slots=True)
class CalibrateCoastdown:
    """Parasitic-loss calibration, mode 1: the unloaded rollers coast down against a constant force."""

    v_start: Quantity
    v_end: Quantity
    brake_force: Quantity
    band_width: Quantity | None
    timeout: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class CalibrateSpeeds:
    """Parasitic-loss calibration, mode 2: the unloaded rollers held at a series of speeds."""

    v_low: Quantity
    v_high: Quantity
    step: Quantity
    dwell: Quantity | None
    timeout: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class SetDyno:
    """The dyno set coefficients: the target, explicit ones, or the target less the car's losses
    (given, or the last coastdown's fit: a vehicle-loss coastdown)."""

    base: str  # "target" | "given" | "target minus" | "target minus measured" | "zero"
    coefficients: tuple  # (f0, f1, f2) Quantities or None, for "given" and "target minus"
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class AdjustDyno:
    """Road-load setting: set <- set - (measured - target), from the step's last coastdown."""

    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class ChangeCar:
    """Another car on the rollers (the bench keeps its setting): a variant measured as the reference."""

    path: str
    span: Span
    path_span: Span
    timeout: Quantity | None = None


@dataclass(frozen=True, slots=True)
class Prompt:
    """The operator confirms before the run goes on; the bench holds the speed (or stands still)."""

    text: str
    standstill: bool
    timeout: Quantity | None
    span: Span


@dataclass(frozen=True, slots=True)
class Note:
    """A line for the event log and the report."""

    text: str
    span: Span
    timeout: None = None


@dataclass(frozen=True, slots=True)
class Confirm:
    """A yes-or-no question to the operator; a no fails the step or stops the run (`otherwise`)."""

    text: str
    timeout: Quantity | None
    otherwise: str  # fail | stop
    span: Span


Action = (Accelerate | Hold | ShiftNeutral | ShiftGear | ShiftAuto | Coast | Coastdown | Wait | DriveCycle
          | ShiftManoeuvre | DecelerateWith | SetEnv | WhenSet | CalibrateCoastdown | CalibrateSpeeds | SetDyno
          | AdjustDyno | ChangeCar | Prompt | Note | Confirm)


@dataclass(frozen=True, slots=True)
class Repeat:
    count: int
    body: tuple["Statement", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class RepeatUntil:
    """Repeat the body until the condition on the step's results holds, at most `max_passes` times.
    The condition is judged whenever a coastdown in the body completes, and after each pass."""

    condition: Condition
    max_passes: int
    body: tuple["Statement", ...]
    span: Span


# ---- criteria -----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class BandRange:
    op: str  # "above", "below", "at or above", "at or below"
    speed: Quantity


@dataclass(frozen=True, slots=True)
class BandTimeCheck:
    tolerance: Quantity  # ratio
    band_range: BandRange | None
    span: Span


@dataclass(frozen=True, slots=True)
class CoefCheck:
    coef: str  # f0 | f1 | f2
    tolerance: Quantity  # ratio
    span: Span


@dataclass(frozen=True, slots=True)
class Window:
    kind: str  # "step" | "end" | "last" | "first"
    duration: Quantity | None = None


@dataclass(frozen=True, slots=True)
class SignalCheck:
    agg: str | None  # None (every sample) | "max" | "min" | "mean"
    signal: SignalRef
    kind: str  # "compare" | "between" | "equal"
    op: str | None
    value: Quantity  # compare: limit; between: low; equal: nominal
    high: Quantity | None  # between: high
    tol: Quantity | None  # equal: tolerance (absolute in the signal's dimension, or a ratio)
    tol_relative: bool
    window: Window
    span: Span


@dataclass(frozen=True, slots=True)
class TraceWindowCheck:
    kind: str  # "epa" | "wltp"
    span: Span
    kind_span: Span


@dataclass(frozen=True, slots=True)
class MetricCheck:
    """A check on a figure the step computes: a trace index (rmsse, iwr, ...) or a shift metric."""

    agg: str | None  # for shift metrics: every shift (None), or max/min/mean over the shifts
    metric: SignalRef
    kind: str  # "compare" | "between" | "equal"
    op: str | None
    value: Quantity
    high: Quantity | None
    tol: Quantity | None
    tol_relative: bool
    span: Span


@dataclass(frozen=True, slots=True)
class CorrectToReference:
    """The step's coastdown results corrected to a reference set of ambient conditions (GTR 15 form)."""

    reference: str  # gtr15 | nbr10312 | j2263
    k0_per_K: float | None  # None: the regulation's 8.6e-3
    span: Span
    ref_span: Span


@dataclass(frozen=True, slots=True)
class Predict:
    """The VW coastdown study's variant prediction from a reference step and a variant step."""

    reference_step: str
    variant_step: str
    span: Span
    reference_span: Span
    variant_span: Span


@dataclass(frozen=True, slots=True)
class PredictionCheck:
    tolerance: Quantity  # ratio
    v_low: Quantity
    v_high: Quantity
    span: Span


Criterion = (BandTimeCheck | CoefCheck | SignalCheck | TraceWindowCheck | MetricCheck | CorrectToReference
             | Predict | PredictionCheck)
Statement = Action | Repeat | RepeatUntil | Criterion


def actions(body):
    """Every action of a body, in order, the bodies of `repeat` and `repeat until` included."""
    for node in body:
        if isinstance(node, (Repeat, RepeatUntil)):
            yield from actions(node.body)
        else:
            yield node


@dataclass(frozen=True, slots=True)
class Step:
    name: str
    body: tuple[Action | Repeat, ...]
    checks: tuple[Criterion, ...]
    timeout: Quantity | None
    span: Span
    calls: tuple[tuple[str, int], ...] = ()  # the procedures called in it: (name, line of the call)


@dataclass(frozen=True, slots=True)
class Monitor:
    condition: Condition  # what must hold; the reaction fires when it does not
    reaction: str  # "stop" | "warn"
    span: Span


@dataclass(frozen=True, slots=True)
class Setting:
    value: object
    span: Span


@dataclass(frozen=True, slots=True)
class Vary:
    """`vary KEY in [a, b, ...]`: one run per value; several vary lines make a grid."""

    key: str  # as written
    values: tuple[float, ...]
    span: Span  # the key


@dataclass(frozen=True, slots=True)
class Sample:
    """`sample KEY ~ normal(mean, sd) n N seed S` (or uniform(low, high)): a Monte Carlo study."""

    key: str
    distribution: str  # "normal" | "uniform"
    a: float
    b: float
    n: int
    seed: int
    span: Span


@dataclass(frozen=True, slots=True)
class Sequence:
    path: str
    name: str | None
    vehicle: Setting | None  # str path as written
    bench: Setting | None  # str name or path
    timestep: Quantity | None
    record_rate: Quantity | None
    seed: int | None
    steps: tuple[Step, ...]
    monitors: tuple[Monitor, ...]
    source: str = field(repr=False, default="")
    physics_step: Quantity | None = None
    road_load: Setting | None = None  # "physical" | "coefficients"
    control: Setting | None = None  # "speed" | "force": how the bench simulates the road
    calibration: Setting | None = None  # a saved parasitic-loss calibration (file path)
    variations: tuple[Vary | Sample, ...] = ()  # a study: the runs of maneuver regress (docs/regression.md)
    params: tuple[Param, ...] = ()  # `param` lines: the values a run may set (plan/parameters.py)
    uses: tuple[Use, ...] = ()  # `use` lines: files of procedures (plan/library.py)
    procedures: tuple[Procedure, ...] = ()
