"""Shared procedures: `use "common/warmup.mnv"` and `warm_up(speed = 100 km/h)`.

A call is replaced by its procedure's statements before the rules run, so the checker and the run
see only statements; the procedure's checks join the calling step's. The statements keep their
spans in the file that defines them, with an origin (errors.Origin) that says which file that is
and adds a note at each call that led there; an argument's value keeps its own span (in the call).

A used file is read as data (a .mnv file of `use` lines and procedures, relative to the file that
uses it, found through plan/files.py); a cycle of `use` is an error, as is a procedure that calls
itself.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path

from maneuver.dsl.parser import read_source
from maneuver.dsl.recover import parse_all
from maneuver.errors import Origin, SourceError, SourceNote, Span, located
from maneuver.model import sequence as m
from maneuver.plan import files

_CRITERIA = (m.BandTimeCheck, m.CoefCheck, m.SignalCheck, m.TraceWindowCheck, m.MetricCheck, m.CorrectToReference,
             m.Predict, m.PredictionCheck)


@dataclass(frozen=True)
class Defined:
    """A procedure and the file it is written in (path None: the sequence's own)."""

    proc: m.Procedure
    path: str | None
    source: str


@dataclass(frozen=True)
class Caller:
    """Where a call (or a `use`) is written: its file (None: the sequence's), that file's text, and
    the notes that lead there from the sequence (the calls, the `use` lines)."""

    path: str | None
    source: str
    notes: tuple[SourceNote, ...] = ()


class Library:
    """The procedures a sequence can call: its own and those of the files it uses, transitively."""

    def __init__(self, seq: m.Sequence, roots: files.Roots | None = None):
        self.seq = seq
        # where a used file may lie: the sequence's project folder, the shipped data, the lab's
        # allowed folders (plan/files.py gate; docs/security.md)
        self.roots = roots if roots is not None else files.Roots.of(seq.path)
        self.errors: list[SourceError] = []
        self.defined: dict[str, Defined] = {}
        self.loaded: set[Path] = set()
        self._add(seq, Caller(None, seq.source), ((self._key(seq.path), seq.path),))

    def error(self, span: Span, message: str, hint: str | None = None, where: Caller | None = None) -> None:
        path, source = (where.path, where.source) if where is not None and where.path else (self.seq.path,
                                                                                           self.seq.source)
        err = located(span, path, source, message, hint)
        err.notes += where.notes if where is not None else ()
        self.errors.append(err)

    @staticmethod
    def _key(path: str) -> Path:
        try:
            return Path(path).resolve()
        except (OSError, ValueError):
            return Path(path)

    def _add(self, seq: m.Sequence, here: Caller, chain: tuple[tuple[Path, str], ...]) -> None:
        path = here.path
        for proc in seq.procedures:
            old = self.defined.get(proc.name)
            if old is not None:
                self.error(proc.name_span, f"a procedure named '{proc.name}' already exists "
                                           f"({old.path or self.seq.path}, line {old.proc.span.line})", where=here)
                continue
            self.defined[proc.name] = Defined(proc, path, here.source)
        base = Path(path or self.seq.path).parent
        for use in seq.uses:
            self._use(use, base, here, chain)

    def _use(self, use: m.Use, base: Path, here: Caller, chain: tuple[tuple[Path, str], ...]) -> None:
        target = files.relative(base, use.path)
        shown = files.shown(target)
        if not use.path.endswith(".mnv"):
            return self.error(use.span, f"a used file is a .mnv file of procedures, not '{use.path}'", where=here)
        try:
            files.gate(use.path, base, self.roots, "used file")
        except files.OutsideRoots as e:
            return self.error(use.span, str(e), "give the folder with --allow-path DIR, or put the file in the "
                                                "project", where=here)
        if self._key(str(target)).suffix != ".mnv":  # a link named .mnv to a file of another kind
            return self.error(use.span, f"a used file is a .mnv file of procedures, not what '{use.path}' "
                                        "links to", where=here)
        problem = files.not_a_file(target)
        if problem == "not found":
            return self.error(use.span, f"used file not found: {shown}", files.missing_hint(
                target, "paths are relative to the folder of the file that uses them"), where=here)
        if problem is not None:
            return self.error(use.span, files.wrong_kind("used file", target, problem), where=here)
        key = self._key(str(target))
        keys = [k for k, _ in chain]
        if key in keys:
            cycle = " -> ".join([name for _, name in chain[keys.index(key):]] + [shown])
            return self.error(use.span, f"a cycle of use: {cycle}", "a used file cannot use, directly or "
                                                                     "not, the file that uses it", where=here)
        if key in self.loaded:
            return None
        self.loaded.add(key)
        note = SourceNote(here.path or self.seq.path, use.span, "used here", source=here.source)
        notes = (note,) + here.notes
        try:
            text = read_source(target)
        except SourceError as e:
            e.notes = notes
            self.errors.append(e)
            return None
        parsed = parse_all(text, shown)
        for e in parsed.errors:
            e.notes = e.notes + notes
        self.errors += parsed.errors
        if parsed.sequence is not None:
            self._only_procedures(parsed.sequence, Caller(shown, text), notes)
            self._add(parsed.sequence, Caller(shown, text, notes), chain + ((key, shown),))
        return None

    def _only_procedures(self, used: m.Sequence, where: Caller, notes: tuple) -> None:
        """A used file holds `use` lines and procedures: steps, monitors and header lines belong to the
        sequence that runs."""
        extra = [s.span for s in used.steps] + [mon.span for mon in used.monitors] + [p.span for p in used.params]
        extra += [f.span for f in (used.vehicle, used.bench, used.timestep, used.record_rate, used.physics_step,
                                   used.road_load, used.control, used.calibration) if f is not None]
        extra += [v.span for v in used.variations]
        for span in sorted(extra, key=lambda s: (s.line, s.column))[:1]:
            self.errors.append(located(span, where.path, where.source, "a used file holds procedures (and `use` "
                                       "lines) only", "move this to the sequence that uses the file"))
            self.errors[-1].notes += notes

    # ---- calls ----------------------------------------------------------------------------------
    def expand(self) -> m.Sequence:
        """The sequence with every call replaced by its procedure's statements."""
        if not self.defined and not any(isinstance(n, m.Call) for s in self.seq.steps for n in m.actions(s.body)):
            return self.seq
        steps = []
        for step in self.seq.steps:
            calls: list[tuple[str, int]] = []
            body, checks = self._body(step.body, Caller(None, self.seq.source), (), calls, in_repeat=False)
            steps.append(replace(step, body=body, checks=_in_order(step.checks + checks), calls=tuple(calls)))
        return replace(self.seq, steps=tuple(steps))

    def _body(self, body: tuple, caller: Caller, active: tuple[str, ...], calls: list, in_repeat: bool):
        out, checks = [], []
        for node in body:
            if isinstance(node, m.Call):
                stmts, more = self._call(node, caller, active, calls, in_repeat)
                out += stmts
                checks += more
            elif isinstance(node, (m.Repeat, m.RepeatUntil)):
                inner, more = self._body(node.body, caller, active, calls, in_repeat=True)
                out.append(replace(node, body=inner))
                checks += more
            else:
                out.append(node)
        return tuple(out), tuple(checks)

    def _call(self, call: m.Call, caller: Caller, active: tuple[str, ...], calls: list, in_repeat: bool):
        found = self.defined.get(call.name)
        if found is None:
            close = difflib.get_close_matches(call.name, list(self.defined), n=1, cutoff=0.6)
            self.error(call.name_span, f"unknown procedure '{call.name}'", f"did you mean '{close[0]}'?" if close
                       else ("procedures: " + ", ".join(self.defined) if self.defined else
                             'define it in this file or in a file it uses: use "FILE.mnv"'), where=caller)
            return (), ()
        if call.name in active:
            self.error(call.name_span, f"the procedure '{call.name}' calls itself"
                                       + (f" (through {', '.join(active[active.index(call.name) + 1:])})"
                                          if active[-1] != call.name else ""), where=caller)
            return (), ()
        proc, where = found.proc, Caller(found.path, found.source)
        values = self._arguments(call, proc, caller, where)
        if in_repeat and proc.checks:
            self.error(call.span, f"the procedure '{proc.name}' has checks, and checks belong to the step, not "
                                  "inside a repeat", "call it outside the repeat", where=caller)
        if caller.path is None:
            calls.append((proc.name, call.span.line))
        note = SourceNote(caller.path or self.seq.path, call.span, f"in the procedure '{proc.name}', called here",
                          source=caller.source)
        inside = Caller(where.path, where.source, (note,) + caller.notes)  # for the calls in its body
        body, checks = self._body(proc.body, inside, active + (call.name,), calls, in_repeat)
        checks = _in_order(checks + proc.checks)
        origin = Origin(found.path, found.source, (note,), ((proc.name, caller.path, call.span.line),),
                        tuple(_uses(body + checks, values)))
        body, checks = _respan(body, origin), _respan(checks, origin)
        def noted(ref: m.ParamRef, q: m.Quantity) -> m.Quantity | int:
            """The value at its use: its own span (the argument), with a note at the use; a count
            where a count stands."""
            if ref.kind == "count":
                if q.dimension == "count" and q.value == int(q.value) and q.value >= 1:
                    return int(q.value)
                self.errors.append(located(q.span, self.seq.path, self.seq.source,
                                           f"'{ref.name}' = {q.text} stands where a count stands: a whole number, "
                                           "1 or more"))
                return 1
            o, use = q.span.origin, ref.span.origin
            path = use.path if use is not None and use.path else self.seq.path
            text = use.source if use is not None and use.path else self.seq.source
            note = SourceNote(path, ref.span, f"as '{ref.name}' of the procedure '{proc.name}'", source=text)
            origin = Origin(o.path, o.source, (note,) + o.notes, o.calls, o.values) if o else Origin(None, None, (note,))
            return replace(q, span=Span(q.span.line, q.span.column, q.span.length, origin))

        return _substitute(body, values, noted), _substitute(checks, values, noted)

    def _arguments(self, call: m.Call, proc: m.Procedure, caller: Caller, where: Caller) -> dict[str, m.Quantity]:
        """The procedure's parameters -> their values: the call's argument, else the default."""
        formals = {f.name: f for f in proc.formals}
        given: dict[str, m.Quantity] = {}
        for arg in call.arguments:
            if arg.name not in formals:
                close = difflib.get_close_matches(arg.name, list(formals), n=1, cutoff=0.6)
                self.error(arg.span, f"the procedure '{proc.name}' has no parameter '{arg.name}'",
                           f"did you mean '{close[0]}'?" if close else
                           f"its parameters: {', '.join(formals) or 'none'}", where=caller)
            elif arg.name in given:
                self.error(arg.span, f"'{arg.name}' is given twice", where=caller)
            else:
                given[arg.name] = arg.value
        for f in proc.formals:
            if f.name in given:
                continue
            if f.default is None:
                self.error(call.span, f"the procedure '{proc.name}' needs a value for '{f.name}'",
                           f"e.g. {proc.name}({f.name} = ...)", where=caller)
                given[f.name] = m.Quantity(float("nan"), "same", f.name, call.span)  # reported: no echo
                continue
            note = SourceNote(caller.path or self.seq.path, call.span, f"in the procedure '{proc.name}', called here",
                              source=caller.source)
            given[f.name] = _respan(f.default, Origin(where.path, where.source, (note,)))
        return given


def _in_order(checks: tuple) -> tuple:
    """A step's (or a procedure's) checks in the order they are written: a call's where the call is."""
    def line(chk) -> int:
        o = chk.span.origin
        return o.calls[-1][2] if o is not None and o.calls else chk.span.line
    return tuple(sorted(checks, key=line))


def _respan(node, origin: Origin):
    """The node with every span given the origin (a span that has one already, from a deeper call,
    gets this call's note and call after its own)."""
    if isinstance(node, Span):
        o = node.origin
        new = origin if o is None else Origin(o.path, o.source, o.notes + origin.notes, o.calls + origin.calls,
                                              o.values)
        return Span(node.line, node.column, node.length, new)
    if isinstance(node, tuple):
        return tuple(_respan(x, origin) for x in node)
    if is_dataclass(node) and not isinstance(node, type):
        return replace(node, **{f.name: _respan(getattr(node, f.name), origin) for f in fields(node) if f.init})
    return node


def _uses(node, values: dict[str, m.Quantity]):
    """(line, column, length, text) of every use of a procedure's parameter in a node."""
    if isinstance(node, m.ParamRef) and node.name in values:
        q = values[node.name]
        if isinstance(q, m.Quantity):  # (a parameter passed on to a deeper call keeps its name there)
            yield node.span.line, node.span.column, node.span.length, q.text
    elif isinstance(node, tuple):
        for x in node:
            yield from _uses(x, values)
    elif is_dataclass(node) and not isinstance(node, (type, m.Quantity, Span)):
        for f in fields(node):
            yield from _uses(getattr(node, f.name), values)


def _substitute(node, values: dict[str, m.Quantity], noted):
    """Every use of a procedure's parameter replaced by its value, `noted(ref, value)` (other names
    are left for the sequence's parameters, plan/parameters.py)."""
    if isinstance(node, m.ParamRef):
        if node.name not in values:
            return node
        q = values[node.name]
        if not isinstance(q, m.Quantity):
            return q  # a parameter passed on from an outer call: replaced there
        return noted(node, q)
    if isinstance(node, tuple):
        return tuple(_substitute(x, values, noted) for x in node)
    if is_dataclass(node) and not isinstance(node, (type, m.Quantity, Span)):
        changes = {f.name: _substitute(getattr(node, f.name), values, noted) for f in fields(node) if f.init}
        return replace(node, **changes)
    return node


def expand(seq: m.Sequence, roots: files.Roots | None = None) -> tuple[m.Sequence, list[SourceError]]:
    """The sequence with its calls expanded, and the errors of its `use` lines and calls; used files
    must lie inside `roots` (default: the sequence's project folder and the shipped data)."""
    if not seq.uses and not seq.procedures and not _has_call(seq):
        return seq, []
    lib = Library(seq, roots)
    return lib.expand(), lib.errors


def _has_call(seq: m.Sequence) -> bool:
    return any(isinstance(n, m.Call) for s in seq.steps for n in m.actions(s.body))


def holds_procedures_only(seq: m.Sequence) -> bool:
    """A library: procedures (and `use` lines), nothing that runs."""
    return bool(seq.procedures) and not seq.steps and not seq.monitors and seq.vehicle is None
