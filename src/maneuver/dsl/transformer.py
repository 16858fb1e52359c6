"""Parse tree -> model: one transformer method per grammar alternative, each returning a typed,
frozen model node (maneuver.model, and maneuver.settings for what a `set` statement sets).

A meaning the grammar cannot state (an unknown unit, a check inside a repeat) raises SemanticError,
which the parser reports at its position.
"""

from __future__ import annotations

import difflib
from dataclasses import replace

from lark import Token, Transformer, v_args

from maneuver import settings
from maneuver import units
from maneuver.dsl.grammar import keywords, meta_span as _span, token_span as _token_span
from maneuver.dsl.syntax import missing_unit
from maneuver.errors import Span
from maneuver.model import sequence as m
from maneuver.model.signals import METRICS

_DISTRIBUTIONS = {"normal": "normal(mean, sd)", "uniform": "uniform(low, high)"}


_CRITERIA = (m.BandTimeCheck, m.CoefCheck, m.SignalCheck, m.TraceWindowCheck, m.MetricCheck, m.CorrectToReference,
             m.Predict, m.PredictionCheck)


def _zero(meta) -> m.Quantity:
    """The 0 of `A - B > 0`, in A's dimension (set by the checker, which knows the signals)."""
    return m.Quantity(0.0, "same", "0", _span(meta))


class SemanticError(Exception):
    def __init__(self, span: Span, message: str, hint: str | None = None):
        self.span, self.message, self.hint = span, message, hint


@v_args(meta=True, inline=True)
class ToModel(Transformer):
    """One method per grammar alternative; each returns a typed model node."""

    # ---- quantities
    def quantity(self, meta, number: Token, unit: Token) -> m.Quantity:
        u = units.lookup(str(unit))
        if u is None and str(unit) in keywords():  # 'wait 5 timeout': the lexer took a keyword as unit
            raise SemanticError(*missing_unit(number))
        if u is None:
            close = units.suggest(str(unit))
            raise SemanticError(_token_span(unit), f"unknown unit '{unit}'",
                                f"did you mean '{close}'?" if close else "known units: " + ", ".join(units.UNITS))
        return m.Quantity(u.to_si(float(number)), u.dimension, f"{number} {unit}", _span(meta))

    def plain_number(self, meta, number: Token) -> m.Quantity:
        return m.Quantity(float(number), "count", str(number), _token_span(number))

    # ---- parameters: a name where a quantity or a count stands (plan/parameters.py gives its value)
    def param_ref(self, meta, name: Token) -> m.ParamRef:
        return m.ParamRef(str(name), _token_span(name))

    def count(self, meta, n: Token) -> int:
        return int(n)

    def count_ref(self, meta, name: Token) -> m.ParamRef:
        return m.ParamRef(str(name), _token_span(name), "count")

    def h_param(self, meta, name: Token, default):
        if isinstance(default, m.ParamRef):
            raise SemanticError(default.span, "a parameter's default is a quantity or a number, not a name",
                                "e.g. param v_high = 125 km/h, or param repeats = 3")
        return ("param", m.Param(str(name), default, _token_span(name)))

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
            raise SemanticError(_token_span(dist), f"unknown distribution '{dist}'", f"did you mean '{close[0]}'?"
                                if close else "write normal(mean, sd) or uniform(low, high)")
        if int(n) < 1:
            raise SemanticError(_token_span(n), "a study samples at least once: n 1 or more")
        a, b = float(a), float(b)
        if str(dist) == "normal" and b <= 0.0:
            raise SemanticError(_span(meta), f"normal(mean, sd) needs a standard deviation above zero, got {b:g}")
        if str(dist) == "uniform" and b <= a:
            raise SemanticError(_span(meta), f"uniform(low, high) needs high above low, got {a:g} and {b:g}")
        return ("vary", m.Sample(key.value, str(dist), a, b, int(n), int(seed), key.span))

    # ---- procedures and `use`
    def h_use(self, meta, s):
        return ("use", m.Use(str(s)[1:-1], _token_span(s)))

    def formal(self, meta, name, default):
        return m.Formal(str(name), default, _token_span(name))

    def argument(self, meta, name, value):
        return m.Argument(str(name), value, _token_span(name))

    def call(self, meta, name, *arguments):
        return m.Call(str(name), tuple(a for a in arguments if a is not None), _span(meta), _token_span(name))

    def procedure(self, meta, name, *parts):
        formals = tuple(p for p in parts if isinstance(p, m.Formal))
        stmts = [p for p in parts if p is not None and not isinstance(p, m.Formal)]
        body = tuple(s for s in stmts if not isinstance(s, _CRITERIA))
        checks = tuple(s for s in stmts if isinstance(s, _CRITERIA))
        return m.Procedure(str(name), formals, body, checks, _span(meta), _token_span(name))

    # ---- blocks
    def step(self, meta, name, timeout, *stmts):
        body = tuple(s for s in stmts if not isinstance(s, _CRITERIA))
        checks = tuple(s for s in stmts if isinstance(s, _CRITERIA))
        return m.Step(str(name), body, checks, timeout, _span(meta))

    def repeat(self, meta, count, *stmts):
        for s in stmts:
            if isinstance(s, _CRITERIA):
                raise SemanticError(s.span, "checks belong to the step, not inside a repeat",
                                    "move the check out of the repeat block; it is judged for every repetition")
        return m.Repeat(count, tuple(stmts), _span(meta))

    def repeat_until(self, meta, cond, count, *stmts):
        self.repeat(meta, count, *stmts)  # the same rule on checks
        if isinstance(count, int) and count < 1:
            raise SemanticError(_span(meta), "a repeat until needs at least one pass ('at most 1' or more)")
        return m.RepeatUntil(cond, count, tuple(stmts), _span(meta))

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

    def until(self, meta, cond):
        return cond

    def accelerate(self, meta, speed, rate, until, timeout):
        return m.Accelerate(speed, rate, timeout, _span(meta), until)

    def hold(self, meta, speed, duration, until, timeout):
        return m.Hold(speed, duration, timeout, _span(meta), until)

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

    def set_env(self, meta, setting: settings.Setting):
        span = _span(meta)
        return m.SetEnv(replace(setting, span=span), span)

    def when_set(self, meta, cond, setting: settings.Setting):
        span = _span(meta)  # a setting's errors point at its whole statement
        return m.WhenSet(cond, replace(setting, span=span), span)

    # ---- settings (maneuver/settings/): one method per `setting` alternative, `set_<what>`
    def set_wind(self, meta, speed, direction):
        return settings.Wind(speed, direction, _span(meta))

    def set_grade(self, meta, q):
        return settings.Grade(q, _span(meta))

    def set_bend(self, meta, radius, side):
        return settings.Bend(radius, side, _span(meta))

    def side(self, meta, tok):
        return str(tok)

    def set_straight(self, meta):
        return settings.Straight(_span(meta))

    def set_temperature(self, meta, q):
        return settings.Temperature(q, _span(meta))

    def set_pressure(self, meta, q):
        return settings.Pressure(q, _span(meta))

    def set_surface(self, meta, *parts):
        return settings.RoadSurface(tuple(parts), _span(meta))

    def surface_spec(self, meta, wheels, name):
        return settings.SurfacePart(wheels or "all", str(name), _token_span(name))

    def surface_raw(self, meta, wheels, c1, c2, c3, c4, c5):
        """Raw coefficients of the tyre law; c4 in s/m, c5 in kN^-2 (plain numbers)."""
        return settings.SurfacePart(wheels or "all", settings.TyreLaw(c1, c2, c3, c4, c5), _span(meta))

    def set_rolling_resistance(self, meta, x):
        span = _span(meta)  # a name there is a rolling-resistance model's, never a parameter's
        return settings.RollingResistance(x if isinstance(x, m.Quantity) else x.name, span, span)

    def wheels(self, meta, tok):
        return str(tok)

    def set_cd(self, meta, q):
        return settings.Cd(q, _span(meta))

    def set_frontal_area(self, meta, q):
        return settings.FrontalArea(q, _span(meta))

    def set_mass(self, meta, q):
        return settings.Mass(q, _span(meta))

    def set_trailer(self, meta, q):
        return settings.Trailer(q, _span(meta))

    def set_road_profile(self, meta, tok):
        return settings.RoadProfileFile(str(tok)[1:-1], _token_span(tok), _span(meta))

    def set_brake(self, meta, wheels, q):
        return settings.Brake(wheels, q, _span(meta))

    def set_control(self, meta, tok):
        return settings.ControlMode(str(tok), _span(meta))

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
        return n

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

    # ---- the operator (docs/console.md)
    def prompt(self, meta, s, standstill, timeout):
        return m.Prompt(str(s)[1:-1], standstill is not None, timeout, _span(meta))

    def standstill(self, meta):
        return True

    def note(self, meta, s):
        return m.Note(str(s)[1:-1], _span(meta))

    def confirm(self, meta, s, timeout, otherwise):
        return m.Confirm(str(s)[1:-1], timeout, otherwise, _span(meta))

    def confirm_else(self, meta, tok):
        return str(tok)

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

    def negate(self, meta, term):
        return m.Not(term, _span(meta))

    def _against(self, meta, sig: m.SignalRef, q):
        """`A > B` is `A - B > 0`: a signal on the right becomes a difference on the left."""
        if not isinstance(q, m.SignalRef):
            return sig, q
        if sig.op is not None:
            raise SemanticError(_span(meta), "compare a signal with one other signal at a time")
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
                raise SemanticError(_span(meta), f"'{sig.name}' is a figure of the whole step; it takes no window")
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
