"""Text -> model. Parses .mnv text with the LALR grammar in mnv.lark and builds the frozen model.

Parsing never starts anything and never reads a vehicle or bench; the checker does that.
Every lark error is turned into a SequenceSyntaxError with the file position and, where a keyword
or unit was misspelt, a did-you-mean.
"""

from __future__ import annotations

import difflib
import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError
from lark.indenter import Indenter

from maneuver import units
from maneuver.errors import SequenceSemanticError, SequenceSyntaxError, Span
from maneuver.model import sequence as m
from maneuver.model.signals import METRICS


class _IndentError(Exception):
    def __init__(self, token: Token, message: str):
        self.token = token
        self.message = message


class _MnvIndenter(Indenter):
    NL_type = "_NL"
    OPEN_PAREN_types: list[str] = ["LPAR"]
    CLOSE_PAREN_types: list[str] = ["RPAR"]
    INDENT_type = "_INDENT"
    DEDENT_type = "_DEDENT"
    tab_len = 8

    def handle_NL(self, token: Token):
        if self.paren_level > 0:
            return
        yield token
        indent_str = token.rsplit("\n", 1)[1]
        indent = indent_str.count(" ") + indent_str.count("\t") * self.tab_len
        if indent > self.indent_level[-1]:
            self.indent_level.append(indent)
            yield Token.new_borrow_pos(self.INDENT_type, indent_str, token)
        else:
            while indent < self.indent_level[-1]:
                self.indent_level.pop()
                yield Token.new_borrow_pos(self.DEDENT_type, indent_str, token)
            if indent != self.indent_level[-1]:
                raise _IndentError(token, "this line's indentation matches no enclosing block")


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = resources.files("maneuver.dsl").joinpath("mnv.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", postlex=_MnvIndenter(), propagate_positions=True,
                maybe_placeholders=True, cache=False)


# Human names for the grammar's terminals, used in "expected ..." messages.
_TERMINAL_NAMES = {
    "NUMBER": "a number",
    "DECEL": "'dyno' or 'brakes'",
    "ROADLOAD": "'physical' or 'coefficients'",
    "INT": "a whole number",
    "UNIT": "a unit",
    "NAME": "a name",
    "STRING": 'a "quoted string"',
    "CMP": "a comparison (<, <=, >, >=)",
    "_NL": "end of line",
    "_INDENT": "an indented block",
    "_DEDENT": "the end of the block",
    "$END": "end of file",
    "COLON": "':'",
    "LPAR": "'('",
    "RPAR": "')'",
    "EQUAL": "'='",
    "__ANON_0": "'+-'",
}


def _keywords_of(expected: set[str], parser: Lark) -> list[str]:
    """The literal keywords among the expected terminals."""
    out = []
    for name in expected:
        term = next((t for t in parser.terminals if t.name == name), None)
        if term is not None and term.pattern.type == "str" and term.pattern.value.isalpha():
            out.append(term.pattern.value)
    return sorted(out)


def _describe(expected: set[str], parser: Lark) -> str:
    words = []
    for name in sorted(expected):
        term = next((t for t in parser.terminals if t.name == name), None)
        if term is not None and term.pattern.type == "str":
            words.append(f"'{term.pattern.value}'")
        else:
            words.append(_TERMINAL_NAMES.get(name, name))
    words = sorted(set(words))
    if len(words) > 24:  # every statement keyword fits; long lists of anything else are cut
        words = words[:24] + ["..."]
    return ", ".join(words)


def _expected(err: UnexpectedInput) -> set[str]:
    """The terminals the parser really accepts at the error (lark's own set is the lexer state's,
    which for LALR is often far wider, or misses the indenter's tokens)."""
    ip = getattr(err, "interactive_parser", None)
    if ip is not None:
        try:
            return set(ip.accepts())
        except LarkError:
            pass
    return set(getattr(err, "expected", None) or getattr(err, "allowed", None) or ())


@lru_cache(maxsize=1)
def _keywords() -> frozenset[str]:
    """Every keyword of the language ('hold', 'for', 'timeout', ...)."""
    return frozenset(t.pattern.value for t in _parser().terminals
                     if t.pattern.type == "str" and t.pattern.value.isalpha())


def _missing_unit(path: str, text: str, number: Token) -> SequenceSyntaxError:
    return SequenceSyntaxError(path, _token_span(number), f"missing unit after the number {number}",
                               hint=f"write the unit after the number, e.g. {number} km/h or {number} s",
                               source=text)


def _unit_problem(path: str, text: str, err: UnexpectedInput, expected: set[str]) -> SequenceSyntaxError | None:
    """A parse error right after a number whose unit is missing (or is a keyword, which the lexer
    read as a unit) is reported as what it is."""
    ip = getattr(err, "interactive_parser", None)
    stack = list(ip.parser_state.value_stack) if ip is not None else []
    last = stack[-1] if stack else None
    if isinstance(err, UnexpectedToken) and isinstance(last, Token) and last.type == "NUMBER" and "UNIT" in expected:
        return _missing_unit(path, text, last)
    if (isinstance(last, Token) and last.type == "UNIT" and units.lookup(str(last)) is None and len(stack) >= 2
            and isinstance(stack[-2], Token) and stack[-2].type == "NUMBER"):
        if str(last) in _keywords():
            return _missing_unit(path, text, stack[-2])
        return SequenceSyntaxError(path, _token_span(last), f"unknown unit '{last}'", hint=_unit_hint(str(last)),
                                   source=text)
    return None


def _token_span(tok: Token) -> Span:
    line = tok.line or 1
    col = tok.column or 1
    return Span(line, col, max(1, len(str(tok).split("\n")[0])))


def _syntax_error(path: str, text: str, err: UnexpectedInput | _IndentError) -> SequenceSyntaxError:
    parser = _parser()
    if isinstance(err, _IndentError):
        tok = err.token
        line = (tok.end_line or tok.line or 1)
        return SequenceSyntaxError(path, Span(line, 1, 1), err.message,
                                   hint="indent each block consistently (4 spaces is usual)", source=text)
    expected = _expected(err)
    unit_problem = _unit_problem(path, text, err, expected)
    if unit_problem is not None:
        return unit_problem
    if isinstance(err, UnexpectedCharacters):
        ch = text[err.pos_in_stream] if 0 <= err.pos_in_stream < len(text) else "?"
        word = _word_at(text, err.pos_in_stream)
        if "UNIT" in expected:
            return SequenceSyntaxError(path, Span(err.line, err.column, max(1, len(word))),
                                       f"expected a unit after the number, found '{word or ch}'",
                                       hint=_unit_hint(word), source=text)
        if ch == '"':
            return SequenceSyntaxError(path, Span(err.line, err.column, max(1, len(word))),
                                       "this string has no closing '\"'", hint="a string ends on the line it starts",
                                       source=text)
        return SequenceSyntaxError(path, Span(err.line, err.column, max(1, len(word))),
                                   f"unexpected character '{ch}'",
                                   hint=f"expected {_describe(expected, parser)}" if expected else None,
                                   source=text)
    if isinstance(err, UnexpectedEOF) or (isinstance(err, UnexpectedToken) and err.token.type == "$END"):
        # point just after the last thing written, not at trailing blank or comment lines
        lines = text.split("\n")  # as lark counts lines: only '\n' ends one
        n = len(lines)
        while n > 1 and lines[n - 1].strip()[:1] in ("", "#"):
            n -= 1
        return SequenceSyntaxError(path, Span(n, _end_of_code(lines[n - 1]), 1), "unexpected end of file",
                                   hint=f"expected {_describe(expected, parser)}" if expected else None,
                                   source=text)
    assert isinstance(err, UnexpectedToken)
    tok = err.token
    value = str(tok)
    span = _token_span(tok)
    if tok.type in ("_INDENT",):
        return SequenceSyntaxError(path, Span(tok.end_line or span.line, 1, 1), "unexpected indentation",
                                   hint="only the statements of a step, a repeat or a monitor block are indented",
                                   source=text)
    if tok.type == "_NL" or tok.type == "_DEDENT":
        line = tok.line or 1
        lines = text.split("\n")
        col = _end_of_code(lines[line - 1]) if 0 < line <= len(lines) else 1
        return SequenceSyntaxError(path, Span(line, col, 1), "unexpected end of line",
                                   hint=f"expected {_describe(expected, parser)}", source=text)
    if expected == {"_INDENT"}:
        return SequenceSyntaxError(path, span, "expected an indented block after the line that ends in ':'",
                                   hint="indent the statements of a step, a repeat or a monitor block "
                                        "(4 spaces is usual)", source=text)
    if value in _HEADER_KEYWORDS and tok.type != "NAME":
        return SequenceSyntaxError(path, span, f"'{value}' belongs to the header, before the first step or monitor",
                                   hint="move this line to the top of the file", source=text)
    keywords = _keywords_of(expected, parser)
    if keywords and value.replace("_", "").isalnum():
        close = difflib.get_close_matches(value, keywords, n=1, cutoff=0.6)
        if close:
            return SequenceSyntaxError(path, span, f"unknown keyword '{value}'",
                                       hint=f"did you mean '{close[0]}'?", source=text)
        what = "statement" if {"hold", "coastdown", "check"} & set(keywords) else "word"
        return SequenceSyntaxError(path, span, f"unknown {what} '{value}'",
                                   hint=f"expected {_describe(expected, parser)}", source=text)
    return SequenceSyntaxError(path, span, f"unexpected '{value}'",
                               hint=f"expected {_describe(expected, parser)}", source=text)


def _end_of_code(line: str) -> int:
    """The column just after the last thing written on a line, before any comment."""
    return len(re.sub(r'#[^"]*$', "", line).rstrip()) + 1


_HEADER_KEYWORDS = {"sequence", "vehicle", "bench", "timestep", "record", "seed", "vary", "sample"}
_DISTRIBUTIONS = {"normal": "normal(mean, sd)", "uniform": "uniform(low, high)"}


def _word_at(text: str, pos: int) -> str:
    end = pos
    while end < len(text) and not text[end].isspace():
        end += 1
    return text[pos:end]


def _unit_hint(word: str) -> str:
    close = units.suggest(word) if word else None
    return f"did you mean '{close}'?" if close else "units are written after the number, e.g. 80 km/h"


def _span(meta) -> Span:
    if getattr(meta, "empty", True):
        return Span(1, 1, 1)
    length = (meta.end_column - meta.column) if meta.end_line == meta.line else 1
    return Span(meta.line, meta.column, max(1, length))


_CRITERIA = (m.BandTimeCheck, m.CoefCheck, m.SignalCheck, m.TraceWindowCheck, m.MetricCheck, m.CorrectToReference,
             m.Predict, m.PredictionCheck)


def _zero(meta) -> m.Quantity:
    """The 0 of `A - B > 0`, in A's dimension (set by the checker, which knows the signals)."""
    return m.Quantity(0.0, "same", "0", _span(meta))


class _Semantic(Exception):
    def __init__(self, span: Span, message: str, hint: str | None = None):
        self.span, self.message, self.hint = span, message, hint


@v_args(meta=True, inline=True)
class _ToModel(Transformer):
    """One method per grammar alternative; each returns a typed model node."""

    # ---- quantities
    def quantity(self, meta, number: Token, unit: Token) -> m.Quantity:
        u = units.lookup(str(unit))
        if u is None and str(unit) in _keywords():  # 'wait 5 timeout': the lexer took a keyword as unit
            raise _Semantic(_token_span(number), f"missing unit after the number {number}",
                            f"write the unit after the number, e.g. {number} km/h or {number} s")
        if u is None:
            close = units.suggest(str(unit))
            raise _Semantic(_token_span(unit), f"unknown unit '{unit}'",
                            f"did you mean '{close}'?" if close else "known units: " + ", ".join(units.UNITS))
        return m.Quantity(u.to_si(float(number)), u.dimension, f"{number} {unit}", _span(meta))

    def plain_number(self, meta, number: Token) -> m.Quantity:
        return m.Quantity(float(number), "count", str(number), _token_span(number))

    # ---- header
    def h_sequence(self, meta, s):
        return ("name", m.Setting(str(s)[1:-1], _token_span(s)))

    def h_vehicle(self, meta, s):
        return ("vehicle", m.Setting(str(s)[1:-1], _token_span(s)))

    def h_bench(self, meta, s):
        v = str(s)
        return ("bench", m.Setting(v[1:-1] if v.startswith('"') else v, _token_span(s)))

    def h_no_vehicle(self, meta):
        return ("vehicle", m.Setting(None, _span(meta)))  # unloaded rollers: no car on the bench

    def h_control(self, meta, tok):
        return ("control", m.Setting(str(tok), _token_span(tok)))

    def h_calibration(self, meta, s):
        return ("calibration", m.Setting(str(s)[1:-1], _token_span(s)))

    def h_timestep(self, meta, q):
        return ("timestep", q)

    def h_physics_step(self, meta, q):
        return ("physics_step", q)

    def h_record(self, meta, q):
        return ("record_rate", q)

    def h_seed(self, meta, n):
        return ("seed", m.Setting(int(n), _token_span(n)))

    def parameter(self, meta, *names):
        return m.Setting(".".join(str(n) for n in names), _span(meta))

    def h_vary(self, meta, key, *numbers):
        return ("vary", m.Vary(key.value, tuple(float(x) for x in numbers), key.span))

    def h_sample(self, meta, key, dist, a, b, n, seed):
        if str(dist) not in _DISTRIBUTIONS:
            close = difflib.get_close_matches(str(dist), list(_DISTRIBUTIONS), n=1)
            raise _Semantic(_token_span(dist), f"unknown distribution '{dist}'",
                            f"did you mean '{close[0]}'?" if close else "write normal(mean, sd) or uniform(low, high)")
        if int(n) < 1:
            raise _Semantic(_token_span(n), "a study samples at least once: n 1 or more")
        a, b = float(a), float(b)
        if str(dist) == "normal" and b <= 0.0:
            raise _Semantic(_span(meta), f"normal(mean, sd) needs a standard deviation above zero, got {b:g}")
        if str(dist) == "uniform" and b <= a:
            raise _Semantic(_span(meta), f"uniform(low, high) needs high above low, got {a:g} and {b:g}")
        return ("vary", m.Sample(key.value, str(dist), a, b, int(n), int(seed), key.span))

    # ---- blocks
    def step(self, meta, name, timeout, *stmts):
        body = tuple(s for s in stmts if not isinstance(s, _CRITERIA))
        checks = tuple(s for s in stmts if isinstance(s, _CRITERIA))
        return m.Step(str(name), body, checks, timeout, _span(meta))

    def repeat(self, meta, count, *stmts):
        for s in stmts:
            if isinstance(s, _CRITERIA):
                raise _Semantic(s.span, "checks belong to the step, not inside a repeat",
                                "move the check out of the repeat block; it is judged for every repetition")
        return m.Repeat(int(count), tuple(stmts), _span(meta))

    def repeat_until(self, meta, cond, count, *stmts):
        self.repeat(meta, count, *stmts)  # the same rule on checks
        if int(count) < 1:
            raise _Semantic(_span(meta), "a repeat until needs at least one pass ('at most 1' or more)")
        return m.RepeatUntil(cond, int(count), tuple(stmts), _span(meta))

    def monitors(self, meta, *mons):
        return ("monitors", tuple(mons))

    def monitor(self, meta, cond, reaction):
        return m.Monitor(cond, reaction, _span(meta))

    def reaction(self, meta, tok):
        return str(tok)

    # ---- actions
    def timeout(self, meta, q):
        return q

    def rate(self, meta, q):
        return q

    def bands(self, meta, q):
        return q

    def fit(self, meta, *coefs):
        return tuple(coefs)

    def accelerate(self, meta, speed, rate, timeout):
        return m.Accelerate(speed, rate, timeout, _span(meta))

    def hold(self, meta, speed, duration, timeout):
        return m.Hold(speed, duration, timeout, _span(meta))

    def shift_neutral(self, meta):
        return m.ShiftNeutral(_span(meta))

    def shift_gear(self, meta, gear):
        return m.ShiftGear(int(gear), _span(meta))

    def coast(self, meta, cond, timeout):
        return m.Coast(cond, timeout, _span(meta))

    def coastdown(self, meta, v1, v2, bands, fit, timeout):
        return m.Coastdown(v1, v2, bands, fit or ("f0", "f1", "f2"), timeout, _span(meta))

    def wait(self, meta, duration):
        return m.Wait(duration, _span(meta))

    def set_env(self, meta, setting):
        what, values = setting
        return m.SetEnv(what, values, _span(meta))

    def when_set(self, meta, cond, setting):
        what, values = setting
        return m.WhenSet(cond, m.SetEnv(what, values, _span(meta)), _span(meta))

    def set_wind(self, meta, speed, direction):
        return ("wind", (speed, direction))

    def set_grade(self, meta, q):
        return ("grade", (q,))

    def set_bend(self, meta, radius, side):
        return ("bend", (radius, side))

    def side(self, meta, tok):
        return str(tok)

    def set_straight(self, meta):
        return ("straight", ())

    def set_temperature(self, meta, q):
        return ("temperature", (q,))

    def set_pressure(self, meta, q):
        return ("pressure", (q,))

    def set_surface(self, meta, *specs):
        return ("surface", tuple(specs))

    def surface_spec(self, meta, wheels, name):
        return (wheels or "all", str(name), _token_span(name))

    def surface_raw(self, meta, wheels, c1, c2, c3, c4, c5):
        """Raw coefficients of the tyre law; c4 in s/m, c5 in kN^-2 (plain numbers)."""
        return (wheels or "all", ("raw", c1, c2, c3, c4, c5), _span(meta))

    def set_rolling(self, meta, x):
        return ("rolling_resistance", (x if isinstance(x, m.Quantity) else str(x), _span(meta)))

    def wheels(self, meta, tok):
        return str(tok)

    def set_cd(self, meta, q):
        return ("cd", (q,))

    def set_area(self, meta, q):
        return ("frontal_area", (q,))

    def set_mass(self, meta, q):
        return ("mass", (q,))

    def set_trailer(self, meta, q):
        return ("trailer", (q,))

    def set_profile(self, meta, tok):
        return ("road_profile", (str(tok)[1:-1], _token_span(tok)))

    def set_brake(self, meta, wheels, q):
        return ("brake", (q, wheels))

    def h_road_load(self, meta, tok):
        return ("road_load", m.Setting(str(tok), _token_span(tok)))

    def shift_auto(self, meta):
        return m.ShiftAuto(_span(meta))

    def cycle_name(self, meta, tok):
        return (str(tok), False, _token_span(tok))

    def cycle_file(self, meta, tok):
        return (str(tok)[1:-1], True, _token_span(tok))

    def phase(self, meta, tok):
        return str(tok)

    def cycle_repeat(self, meta, n):
        return int(n)

    def drive_cycle(self, meta, ref, phase, repeat, timeout):
        name, is_file, span = ref
        return m.DriveCycle(name, is_file, phase, repeat if repeat is not None else 1, timeout, _span(meta), span)

    def shift_manoeuvre(self, meta, g1, g2, speed, pedal, timeout):
        return m.ShiftManoeuvre(int(g1), int(g2), speed, pedal, timeout, _span(meta))

    def decelerate_with(self, meta, tok):
        return m.DecelerateWith(str(tok), _span(meta))

    # ---- bench procedures
    def dwell(self, meta, q):
        return q

    def calibrate_coastdown(self, meta, v1, v2, force, bands, timeout):
        return m.CalibrateCoastdown(v1, v2, force, bands, timeout, _span(meta))

    def calibrate_speeds(self, meta, v1, v2, step, dwell, timeout):
        return m.CalibrateSpeeds(v1, v2, step, dwell, timeout, _span(meta))

    def dyno_coefs(self, meta, f0, f1, f2):
        return (f0, f1, f2)

    def dyno_target(self, meta):
        return ("target", (None, None, None))

    def dyno_minus_measured(self, meta):
        return ("target minus measured", (None, None, None))

    def dyno_minus(self, meta, coefs):
        return ("target minus", coefs)

    def dyno_given(self, meta, coefs):
        return ("given", coefs)

    def dyno_zero(self, meta):
        return ("zero", (None, None, None))

    def set_dyno(self, meta, setting):
        return m.SetDyno(setting[0], setting[1], _span(meta))

    def adjust_dyno(self, meta):
        return m.AdjustDyno(_span(meta))

    def change_car(self, meta, s, timeout):
        return m.ChangeCar(str(s)[1:-1], _span(meta), _token_span(s), timeout)

    def set_control(self, meta, tok):
        return ("control", (str(tok),))

    def in_tolerance(self, meta):
        return m.InTolerance(_span(meta))

    def check_prediction(self, meta, tol, v1, v2):
        return m.PredictionCheck(tol, v1, v2, _span(meta))

    def correct_reference(self, meta, name, k0):
        return m.CorrectToReference(str(name), float(k0) if k0 is not None else None, _span(meta), _token_span(name))

    def predict(self, meta, ref, var):
        return m.Predict(str(ref), str(var), _span(meta), _token_span(ref), _token_span(var))

    # ---- conditions
    def any_of(self, meta, *terms):
        return terms[0] if len(terms) == 1 else m.AnyOf(tuple(terms), _span(meta))

    def all_of(self, meta, *terms):
        return terms[0] if len(terms) == 1 else m.AllOf(tuple(terms), _span(meta))

    def _against(self, meta, sig: m.SignalRef, q):
        """`A > B` is `A - B > 0`: a signal on the right becomes a difference on the left."""
        if not isinstance(q, m.SignalRef):
            return sig, q
        if sig.op is not None:
            raise _Semantic(_span(meta), "compare a signal with one other signal at a time")
        return m.SignalRef(sig.name, sig.absolute, _span(meta), "-", q), _zero(meta)

    def compare(self, meta, sig, op, q):
        sig, q = self._against(meta, sig, q)
        return m.Compare(sig, str(op), q, _span(meta))

    def between(self, meta, sig, lo, hi):
        return m.Between(sig, lo, hi, _span(meta))

    def sig(self, meta, name):
        return m.SignalRef(str(name), False, _token_span(name))

    def sig_abs(self, meta, name):
        return m.SignalRef(str(name), True, _span(meta))

    def sig_wheel(self, meta, name, wheel):
        return m.SignalRef(f"{name}.{wheel}", False, _span(meta))

    def sig_diff(self, meta, a, b):
        return m.SignalRef(a.name, a.absolute, _span(meta), "-", b)

    def sig_ratio(self, meta, a, b):
        return m.SignalRef(a.name, a.absolute, _span(meta), "/", b)

    # ---- criteria
    def agg(self, meta, tok):
        return str(tok)

    def coef(self, meta, tok):
        return str(tok)

    def check_band_time(self, meta, tol, band_range):
        return m.BandTimeCheck(tol, band_range, _span(meta))

    def check_coef(self, meta, coef, tol):
        return m.CoefCheck(coef, tol, _span(meta))

    def check_trace_window(self, meta, kind):
        return m.TraceWindowCheck(str(kind), _span(meta), _token_span(kind))

    def _signal_or_metric(self, meta, agg, sig, kind, op, value, high, tol, relative, window):
        if sig.name in METRICS and not sig.absolute and sig.op is None:
            if window is not None:
                raise _Semantic(_span(meta), f"'{sig.name}' is a figure of the whole step; it takes no window")
            return m.MetricCheck(agg, sig, kind, op, value, high, tol, relative, _span(meta))
        return m.SignalCheck(agg, sig, kind, op, value, high, tol, relative, window or m.Window("step"), _span(meta))

    def check_compare(self, meta, agg, sig, op, q, window):
        sig, q = self._against(meta, sig, q)
        return self._signal_or_metric(meta, agg, sig, "compare", str(op), q, None, None, False, window)

    def check_between(self, meta, agg, sig, lo, hi, window):
        return self._signal_or_metric(meta, agg, sig, "between", None, lo, hi, None, False, window)

    def check_equal(self, meta, agg, sig, q, tol, window):
        tol_q, relative = tol
        return self._signal_or_metric(meta, agg, sig, "equal", None, q, None, tol_q, relative, window)

    def above(self, meta, q):
        return m.BandRange("above", q)

    def below(self, meta, q):
        return m.BandRange("below", q)

    def at_or_below(self, meta, q):
        return m.BandRange("at or below", q)

    def at_or_above(self, meta, q):
        return m.BandRange("at or above", q)

    def tol_abs(self, meta, q):
        return (q, False)

    def tol_rel(self, meta, q):
        return (q, True)

    def w_step(self, meta):
        return m.Window("step")

    def w_end(self, meta):
        return m.Window("end")

    def w_last(self, meta, q):
        return m.Window("last", q)

    def w_first(self, meta, q):
        return m.Window("first", q)


_HEADER_WORDS = {"name": "sequence", "control": "control", "calibration": "calibration", "record_rate": "record at", "physics_step": "physics step", "road_load": "road load"}


def parse(text: str, path: str | Path = "<string>") -> m.Sequence:
    """Parse .mnv text into a Sequence. Raises SequenceSyntaxError / SequenceSemanticError."""
    path = str(path)
    src = text if text.endswith("\n") else text + "\n"
    try:
        tree = _parser().parse(src)
    except _IndentError as e:
        raise _syntax_error(path, text, e) from None
    except UnexpectedInput as e:
        raise _syntax_error(path, text, e) from None
    except LarkError as e:  # any other parser failure still gets a position
        raise SequenceSyntaxError(path, Span(1, 1, 1), f"cannot parse: {e}", source=text) from e
    try:
        items = _ToModel().transform(tree).children
    except VisitError as e:
        inner = e.orig_exc
        if isinstance(inner, _Semantic):
            raise SequenceSemanticError(path, inner.span, inner.message, inner.hint, source=text) from None
        raise
    fields: dict[str, object] = {}
    variations: list[m.Vary | m.Sample] = []
    steps: list[m.Step] = []
    monitors: list[m.Monitor] = []
    for item in items:
        if isinstance(item, m.Step):
            steps.append(item)
        elif isinstance(item, tuple) and item[0] == "monitors":
            monitors.extend(item[1])
        elif isinstance(item, tuple) and item[0] == "vary":
            variations.append(item[1])
        else:
            key, value = item
            if key in fields:
                span = value.span
                raise SequenceSemanticError(path, span, f"'{_HEADER_WORDS.get(key, key)}' is given twice",
                                            hint="a sequence's header names each setting once", source=text)
            fields[key] = value
    seed = fields.get("seed")
    return m.Sequence(
        path=path,
        name=fields["name"].value if "name" in fields else None,
        vehicle=fields.get("vehicle"),
        bench=fields.get("bench"),
        timestep=fields.get("timestep"),
        physics_step=fields.get("physics_step"),
        road_load=fields.get("road_load"),
        control=fields.get("control"),
        calibration=fields.get("calibration"),
        record_rate=fields.get("record_rate"),
        seed=seed.value if seed else None,
        steps=tuple(steps),
        monitors=tuple(monitors),
        source=text,
        variations=tuple(variations),
    )


def parse_file(path: str | Path) -> m.Sequence:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SequenceSyntaxError(str(path), Span(1, 1, 1), "no such file", source="") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SequenceSyntaxError(str(path), Span(1, 1, 1), f"cannot read the file: {e}", source="") from None
    return parse(text, path)
