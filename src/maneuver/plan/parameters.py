"""A sequence's parameters (`param v_high = 125 km/h`): every use of a name takes the parameter's
value, from the command line (`--set v_high=130km/h`), a study's run (`vary`/`sample`, a regress
matrix) or the `param` line's default, in that order of precedence.

A value keeps its own spelling (`130 km/h`), and its span is the use's, with a note at the value's
origin: the rules then check units and ranges at each use as they check a number written there,
and an error says both where the value is used and where it came from.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, fields, is_dataclass, replace

from maneuver import units
from maneuver.errors import Origin, SourceError, SourceNote, Span, located
from maneuver.model import sequence as m
from maneuver.model.signals import SIGNALS

COMMAND_LINE = "<command line>"
_HEADER = Span(1, 1, 1)
_VALUE = re.compile(r"^\s*(-?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S*)\s*$")


@dataclass(frozen=True)
class Value:
    """A parameter's value for one check: the quantity, and a note at where it was given."""

    quantity: m.Quantity
    note: SourceNote


def unit_of(q: m.Quantity) -> str | None:
    """The unit a quantity was written in ('km/h' of '125 km/h'); None for a plain number."""
    parts = q.text.split(maxsplit=1)
    return parts[1] if len(parts) == 2 else None


def _from_text(param: m.Param, text: str) -> m.Quantity | str:
    """`--set NAME=TEXT`'s value, or what is wrong with it."""
    found = _VALUE.match(text)
    if found is None:
        return f"'{text}' is not a number with its unit"
    number, unit = found.groups()
    if not unit:
        return m.Quantity(float(number), "count", number, _HEADER)
    u = units.lookup(unit)
    if u is None:
        close = units.suggest(unit)
        return f"unknown unit '{unit}'" + (f" (did you mean '{close}'?)" if close else "")
    return m.Quantity(u.to_si(float(number)), u.dimension, f"{number} {unit}", _HEADER)


def _varied(param: m.Param, x: float) -> m.Quantity:
    """A study's value, in the unit of the parameter's default (`vary v_high in [120, 130]`: km/h)."""
    unit = unit_of(param.default)
    if unit is None:
        return m.Quantity(x, "count", f"{x:g}", _HEADER)
    return m.Quantity(units.lookup(unit).to_si(x), param.default.dimension, f"{x:g} {unit}", _HEADER)


class Binder:
    """The values of one check of a sequence; collects the errors about them."""

    def __init__(self, seq: m.Sequence, given: dict[str, str] | None, varied: dict[str, float] | None):
        self.seq = seq
        self.errors: list[SourceError] = []
        self.params = {p.name: p for p in seq.params}
        self.values: dict[str, Value] = {}
        self._declare()
        declared = {v.key: v.span for v in seq.variations}  # a `vary`/`sample` line of the sequence's own
        for name, x in (varied or {}).items():
            self._set(name, _varied(self.params[name], x), "in this run of the study",
                      declared.get(name, self.params[name].span))
        for name, text in (given or {}).items():
            self._given(name, text)

    def error(self, span: Span, message: str, hint: str | None = None, notes: tuple = ()) -> None:
        err = located(span, self.seq.path, self.seq.source, message, hint)
        err.notes = err.notes + notes
        self.errors.append(err)

    def _declare(self) -> None:
        for p in self.seq.params:
            if p.name in self.values:
                self.error(p.span, f"a parameter named '{p.name}' already exists (line "
                                   f"{self.values[p.name].note.span.line})")
                continue
            if p.name in SIGNALS:
                self.error(p.span, f"'{p.name}' is a signal's name; a parameter needs a name of its own")
            note = SourceNote(self.seq.path, p.span, f"{p.name} = {p.default.text}, its default", source=self.seq.source)
            self.values[p.name] = Value(p.default, note)

    def _given(self, name: str, text: str) -> None:
        where = f"--set {name}={text}"
        param = self.params.get(name)
        if param is None:
            close = difflib.get_close_matches(name, list(self.params), n=1, cutoff=0.6)
            self.error(_HEADER, f"{where}: the sequence has no parameter '{name}'",
                       f"did you mean '{close[0]}'?" if close else
                       ("its parameters: " + ", ".join(self.params) if self.params else
                        "declare one in the header: param NAME = VALUE"))
            return
        q = _from_text(param, text)
        if isinstance(q, str):
            self.error(param.span, f"{where} (from the command line): {q}")
            return
        self._set(name, q, f"from {where}", _HEADER)

    def _set(self, name: str, q: m.Quantity, origin: str, span: Span) -> None:
        param = self.params[name]
        if q.dimension != param.default.dimension:
            self.error(param.span, f"{name} = {q.text} {origin}: {q.text} is {_a(q.dimension)}, but '{name}' is "
                                   f"{_a(param.default.dimension)} (its default is {param.default.text})")
            return
        self.values[name] = Value(q, SourceNote(COMMAND_LINE if span is _HEADER else self.seq.path, span,
                                                f"{name} = {q.text} {origin}",
                                                source="" if span is _HEADER else self.seq.source))

    # ---- the uses -------------------------------------------------------------------------------
    def use(self, ref: m.ParamRef) -> m.Quantity | int | None:
        """The value at a use; None when the name is not a parameter's."""
        value = self.values.get(ref.name)
        if value is None:
            return None
        q = value.quantity
        o = ref.span.origin or Origin(None, None)  # a use in a procedure: its file's, and the calls'
        span = Span(ref.span.line, ref.span.column, ref.span.length,
                    Origin(o.path, o.source, (value.note,) + o.notes, o.calls))
        if ref.kind == "count":
            if q.dimension != "count" or q.value != int(q.value) or q.value < 1:
                self.error(ref.span, f"'{ref.name}' = {q.text} stands where a count stands: a whole number, 1 or "
                                     "more", notes=(value.note,))
                return 1
            return int(q.value)
        return m.Quantity(q.value, q.dimension, q.text, span)

    def unknown(self, ref: m.ParamRef, signals: bool) -> None:
        names = list(self.params) + (list(SIGNALS) if signals else [])
        close = difflib.get_close_matches(ref.name, names, n=1, cutoff=0.6)
        what = "parameter or signal" if signals else "parameter"
        self.error(ref.span, f"unknown {what} '{ref.name}'", f"did you mean '{close[0]}'?" if close else
                   ("declare it in the header: param NAME = VALUE" if not self.params
                    else "parameters: " + ", ".join(self.params)))


def _a(dimension: str) -> str:
    words = dimension.replace("_", " ")
    return f"an {words}" if words[:1] in "aeiou" else f"a {words}"


def bind(seq: m.Sequence, given: dict[str, str] | None = None,
         varied: dict[str, float] | None = None) -> tuple[m.Sequence, list[SourceError]]:
    """The sequence with every parameter's use replaced by its value, and the errors found."""
    b = Binder(seq, given, varied)
    if not seq.params and not _has_refs(seq):
        return seq, b.errors
    out = replace(seq, steps=_walk(seq.steps, b), monitors=_walk(seq.monitors, b))
    return out, b.errors


def _has_refs(node) -> bool:
    """Whether a node holds a parameter's use (most sequences hold none: nothing to rebuild)."""
    if isinstance(node, m.ParamRef):
        return True
    if isinstance(node, tuple):
        return any(_has_refs(x) for x in node)
    if isinstance(node, m.Sequence):
        return _has_refs(node.steps) or _has_refs(node.monitors)
    if is_dataclass(node) and not isinstance(node, type):
        return any(_has_refs(getattr(node, f.name)) for f in fields(node))
    return False


def _walk(node, b: Binder):
    """The node with every ParamRef replaced (a bare name compared with a signal that is no
    parameter's is the signal: `speed > target_speed`)."""
    if isinstance(node, m.ParamRef):
        value = b.use(node)
        if value is None:
            b.unknown(node, signals=False)
            return _nothing(node) if node.kind == "quantity" else 1
        return value
    if isinstance(node, tuple):
        return tuple(_walk(x, b) for x in node)
    if isinstance(node, (m.Compare, m.SignalCheck, m.MetricCheck)) and isinstance(node.value, m.ParamRef) \
            and node.value.name not in b.values:
        node = _signal_operand(node, b)
    if is_dataclass(node) and not isinstance(node, type) and not isinstance(node, (m.Quantity, m.SignalRef)):
        changes = {}
        for f in fields(node):
            old = getattr(node, f.name)
            new = _walk(old, b)
            if new is not old:
                changes[f.name] = new
        return replace(node, **changes) if changes else node
    return node


def _nothing(ref: m.ParamRef) -> m.Quantity:
    """What stands for a name already reported: a quantity no rule finds fault with (NaN compares
    false, dimension 'same' passes every dimension)."""
    return m.Quantity(float("nan"), "same", ref.name, ref.span)


def _signal_operand(node, b: Binder):
    """`A > B` with B a signal's name: `A - B > 0` (as dsl/transformer.py reads `A > B.wheel`)."""
    ref: m.ParamRef = node.value
    sig = node.signal if not isinstance(node, m.MetricCheck) else node.metric
    if ref.name not in SIGNALS or sig.op is not None or getattr(node, "kind", "compare") != "compare":
        b.unknown(ref, signals=True)
        return replace(node, value=_nothing(ref))
    other = m.SignalRef(ref.name, False, ref.span)
    pair = m.SignalRef(sig.name, sig.absolute, node.span, "-", other)
    zero = m.Quantity(0.0, "same", "0", node.span)
    if isinstance(node, m.MetricCheck):
        return replace(node, metric=pair, value=zero)
    return replace(node, signal=pair, value=zero)
