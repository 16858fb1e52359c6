"""Property: whatever a user writes, `maneuver check` either accepts it or says where it is wrong.

Thousands of random and mutated sequence texts and vehicle / bench files go through the parser and
the checker. Every example must either give a Plan or raise a SourceError / SourceErrors whose
rendering starts with ``path:line:col: error:``; anything else (a KeyError, a ZeroDivisionError, a
lark exception, a hang) is a bug. The runs are derandomized, so CI sees the same examples every time.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import signal
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from maneuver import units
from maneuver.dsl.parser import parse
from maneuver.errors import SourceError, SourceErrors
from maneuver.params.lab import Lab
from maneuver.plan import Plan, check_model, check_sequence
from maneuver.model.signals import SIGNALS

ROOT = Path(__file__).resolve().parent.parent
SEQUENCES = ROOT / "sequences"
VEHICLES = ROOT / "vehicles"
BENCH = ROOT / "src" / "maneuver" / "benches" / "single_roller_2wd.toml"
# a sequence beside the shipped ones, so that "../vehicles/..." resolves (it is never written)
FUZZ_PATH = SEQUENCES / "fuzz.mnv"

PER_EXAMPLE_S = 10.0  # far above the few milliseconds an example takes, even on a slow machine
FAST = dict(deadline=None, derandomize=True, database=None, print_blob=False,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])

RICHER = """\
sequence "rich"
vehicle "../vehicles/compact_1l0_mt.toml"
bench single_roller_2wd
timestep 10 ms
record at 10 Hz
seed 3

step a timeout 30 min:
    shift to gear 2
    accelerate to 100 km/h at 1 m/s^2 timeout 2 min
    hold 100 km/h for 10 s
    shift to neutral
    coast until speed < 20 km/h and abs(accel) <= 1 m/s^2 or time >= 2 min timeout 5 min
    wait 1 s
    accelerate to 130 km/h
    coastdown from 125 km/h to 15 km/h in bands of 10 km/h fit f0 f2 timeout 10 min
    check band_time within 5 % above 55 km/h
    check f2 within 3 % of target
    check mean force between 100 N and 200 N during last 5 s
    check speed = 80 km/h within 2 % at end
    check min force >= -2 kN during first 2 s

monitor:
    speed between 0 km/h and 150 km/h else warn
    abs(force) < 5 kN else stop
"""
# every shipped sample (so new statements get fuzzed as they appear) and one with every older statement
SEEDS = [p.read_text(encoding="utf-8") for p in sorted(SEQUENCES.glob("*.mnv"))] + [RICHER]

KEYWORDS = sorted(set(re.findall(r'"([a-z_0-9]+)"', (ROOT / "src/maneuver/dsl/mnv.lark").read_text())))
UNITS = sorted(units.UNITS) + ["kmh", "KMH", "Km/h", "sec", "°C", "m/s/s", "m/s^-2", "s^2", "kg/m", "mph2", "%%"]
NUMBERS = ["0", "-0", "1", "-1", "3", "0.0001", ".5", "5.", "007", "1e308", "1e999", "-1e999", "1e-400", "2e",
           "99999999999999999999999", "1.2.3", "-", "--1", "nan", "inf", "255", "1000000"]
SYMBOLS = [":", "(", ")", "=", "+-", "<", "<=", ">", ">=", "==", '"', '""', "#", "\\", ",", ".", "/", "^", "'"]
ODD = ["é", "∞", "µs", "\u00a0", "\u2028", "\u200b", "\x00", "\x0c", "\r", "\r\n", "\t", "😀", "ſ", "İ",
       "\ufeff", "\x85", "ｓｔｅｐ"]
NAMES = sorted(SIGNALS) + ["sped", "forse", "gear", "warm_up", "a", "_", "x1", "step2"]
STRINGS = ['"../vehicles/sedan_1600.toml"', '"../vehicles/van_3300.toml"', '"../vehicles/compact_1l0_mt.toml"',
           '"nothere.toml"', '""', '"/"', '"."', '"../vehicles"', '"x" "y"', "single_roller_2wd", "no_such_bench"]
LONG_NAME = '"' + "a" * 300 + '.toml"'  # longer than a file name may be: the OS refuses it
STRINGS.append(LONG_NAME)
VOCAB = KEYWORDS + UNITS + NUMBERS + SYMBOLS + ODD + NAMES + STRINGS
INDENTS = ["", " ", "  ", "   ", "    ", "     ", "        ", "\t", "\t\t", "    \t", "  \t  ", "            "]

POSITION = re.compile(r"^[^\n]*:\d+:\d+: error: ", re.S)


class ExampleTimeout(Exception):
    """One example ran for longer than PER_EXAMPLE_S: a hang."""


@contextlib.contextmanager
def time_limit(seconds: float = PER_EXAMPLE_S):
    """Stop a hanging example (SIGALRM where there is one) and fail a merely slow one."""
    t0 = time.perf_counter()
    use_alarm = hasattr(signal, "setitimer")
    if use_alarm:
        def on_alarm(signum, frame):
            raise ExampleTimeout(f"an example ran for more than {seconds} s")
        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    elapsed = time.perf_counter() - t0
    assert elapsed < seconds, f"an example took {elapsed:.1f} s"


def assert_reported(err: BaseException, paths: set[str]) -> None:
    """A bad input is reported as path:line:col for a file the user wrote."""
    assert isinstance(err, (SourceError, SourceErrors)), f"{type(err).__name__} is not a positioned error: {err}"
    errors = err.errors if isinstance(err, SourceErrors) else [err]
    assert errors, "SourceErrors with no error in it"
    rendered = err.render()
    assert POSITION.match(rendered), rendered
    for e in errors:
        one = e.render()
        assert POSITION.match(one), one
        assert one.startswith(f"{e.path}:{e.span.line}:{e.span.column}: error: "), one
        assert os.path.realpath(e.path) in {os.path.realpath(p) for p in paths}, \
            f"an error about {e.path}, a file the user did not name"
        assert e.span.line >= 1 and e.span.column >= 1 and e.span.length >= 1, e.span
        assert e.message.strip(), "an empty message"
        if e.source:  # the line exists (lines end at '\n', as the parser and tomllib count them)
            assert e.span.line <= e.source.count("\n") + 1, (e.span, one)


# the files a sequence may name: itself, the shipped vehicles and the shipped bench
SHIPPED = {str(FUZZ_PATH), str(BENCH)} | {str(p) for p in VEHICLES.glob("*.toml")}


def check_text(text: str) -> Plan | None:
    with time_limit():
        try:
            plan = check_model(parse(text, FUZZ_PATH))
        except Exception as err:  # noqa: BLE001 - the property is about which exceptions occur
            assert_reported(err, SHIPPED)
            return None
    assert isinstance(plan, Plan)
    assert 1e-4 <= plan.timestep_s <= 0.1 and 0 < plan.record_hz <= 1 / plan.timestep_s + 1e-9
    return plan


# ---- strategies -------------------------------------------------------------------------------
@st.composite
def mutated(draw, seeds: list[str], vocab: list[str], max_ops: int = 5) -> str:
    """A seed text with a few token-, character- and line-level mutations."""
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, max_ops))):
        op = draw(st.sampled_from(["del_tok", "dup_tok", "swap_tok", "ins_tok", "rep_tok", "del_chr", "dup_chr",
                                   "ins_txt", "rep_chr", "indent", "del_line", "dup_line", "swap_line"]))
        if not text:
            text = draw(st.sampled_from(vocab))
            continue
        if op.endswith("_tok"):
            toks = re.split(r"(\s+)", text)
            i, j = draw(st.integers(0, len(toks) - 1)), draw(st.integers(0, len(toks) - 1))
            if op == "del_tok":
                del toks[i]
            elif op == "dup_tok":
                toks.insert(i, toks[i])
            elif op == "swap_tok":
                toks[i], toks[j] = toks[j], toks[i]
            elif op == "ins_tok":
                toks.insert(i, draw(st.sampled_from(["", " "])) + draw(st.sampled_from(vocab)) + " ")
            else:
                toks[i] = draw(st.sampled_from(vocab))
            text = "".join(toks)
        elif op.endswith("_chr") or op == "ins_txt":
            i = draw(st.integers(0, len(text) - 1))
            n = draw(st.integers(1, 8))
            if op == "del_chr":
                text = text[:i] + text[i + n:]
            elif op == "dup_chr":
                text = text[:i] + text[i:i + n] + text[i:]
            elif op == "ins_txt":
                text = text[:i] + draw(st.text(max_size=6)) + text[i:]
            else:
                text = text[:i] + draw(st.characters()) + text[i + 1:]
        else:
            lines = text.split("\n")
            i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            if op == "indent":
                lines[i] = draw(st.sampled_from(INDENTS)) + lines[i].lstrip(" \t")
            elif op == "del_line":
                del lines[i]
            elif op == "dup_line":
                lines.insert(i, lines[i])
            else:
                lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
    if draw(st.booleans()):
        text = text.replace("\n", draw(st.sampled_from(["\r\n", "\n\n", "\n", "\n# c\n"])))
    return text


NUMBER = st.one_of(st.sampled_from(["0", "-0", "1", "5", "10", "15", "55", "80", "125", "130", "200", "201",
                                    "1e999", "-1e999", "1e-400", "0.00001", "-5", "60", "3.6"]),
                   st.integers(-10**6, 10**6).map(str))
QUANTITY = st.tuples(NUMBER, st.sampled_from(sorted(units.UNITS))).map(" ".join)
SIGNAL = st.sampled_from(NAMES + [f"abs({n})" for n in NAMES])
COMPARISON = st.one_of(
    st.tuples(SIGNAL, st.sampled_from(["<", "<=", ">", ">="]), QUANTITY).map(" ".join),
    st.tuples(SIGNAL, QUANTITY, QUANTITY).map(lambda t: f"{t[0]} between {t[1]} and {t[2]}"))
CONDITION = st.tuples(COMPARISON, st.lists(st.tuples(st.sampled_from([" and ", " or "]), COMPARISON), max_size=2)).map(
    lambda t: t[0] + "".join(op + c for op, c in t[1]))


def opt(prefix: str, s: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    return st.one_of(st.just(""), s.map(lambda v: f" {prefix} {v}"))


TIMEOUT = opt("timeout", QUANTITY)
WINDOW = st.sampled_from(["", " during step", " at end"]) | st.tuples(
    st.sampled_from(["last", "first"]), QUANTITY).map(lambda t: f" during {t[0]} {t[1]}")
AGG = st.sampled_from(["", "max ", "min ", "mean "])
BAND = st.tuples(st.sampled_from(["above", "below", "at or above", "at or below"]), QUANTITY).map(" ".join)
# statements that parse, with random values, units and signals: the checker's work
STATEMENT = st.one_of(
    st.tuples(QUANTITY, opt("at", QUANTITY), TIMEOUT).map(lambda t: f"accelerate to {t[0]}{t[1]}{t[2]}"),
    st.tuples(QUANTITY, QUANTITY, TIMEOUT).map(lambda t: f"hold {t[0]} for {t[1]}{t[2]}"),
    st.sampled_from(["shift neutral", "shift to neutral"]),
    st.integers(0, 10**20).map(lambda g: f"shift to gear {g}"),
    st.tuples(CONDITION, TIMEOUT).map(lambda t: f"coast until {t[0]}{t[1]}"),
    st.tuples(QUANTITY, QUANTITY, opt("in bands of", QUANTITY),
              st.sampled_from(["", " fit f0 f2", " fit f0 f1 f2", " fit f2 f0", " fit f0 f0", " fit f1"]),
              TIMEOUT).map(lambda t: f"coastdown from {t[0]} to {t[1]}{t[2]}{t[3]}{t[4]}"),
    QUANTITY.map(lambda v: f"wait {v}"),
    st.tuples(QUANTITY, opt("", BAND)).map(lambda t: f"check band_time within {t[0]}{t[1]}"),
    st.tuples(st.sampled_from(["f0", "f1", "f2"]), QUANTITY).map(lambda t: f"check {t[0]} within {t[1]} of target"),
    st.tuples(AGG, SIGNAL, st.sampled_from(["<", "<=", ">", ">="]), QUANTITY, WINDOW).map(
        lambda t: f"check {t[0]}{t[1]} {t[2]} {t[3]}{t[4]}"),
    st.tuples(AGG, SIGNAL, QUANTITY, QUANTITY, WINDOW).map(
        lambda t: f"check {t[0]}{t[1]} between {t[2]} and {t[3]}{t[4]}"),
    st.tuples(AGG, SIGNAL, QUANTITY, st.sampled_from(["+-", "within"]), QUANTITY, WINDOW).map(
        lambda t: f"check {t[0]}{t[1]} = {t[2]} {t[3]} {t[4]}{t[5]}"),
    # the bench procedures (issue 5)
    st.tuples(QUANTITY, QUANTITY, QUANTITY, opt("in bands of", QUANTITY), TIMEOUT).map(
        lambda t: f"calibrate losses by coastdown from {t[0]} to {t[1]} against {t[2]}{t[3]}{t[4]}"),
    st.tuples(QUANTITY, QUANTITY, QUANTITY, opt("hold", QUANTITY), TIMEOUT).map(
        lambda t: f"calibrate losses at speeds from {t[0]} to {t[1]} every {t[2]}{t[3]}{t[4]}"),
    st.sampled_from(["set dyno target", "set dyno zero", "set dyno target minus measured", "adjust dyno",
                     "set control force", "set control speed", 'change car "../vehicles/compact_1l0_at.toml"',
                     'change car "nothere.toml"', "correct to reference gtr15", "correct to reference j2263 k0 0.01",
                     "correct to reference nbr", "predict variant from step a and step b"]),
    st.tuples(st.sampled_from(["set dyno", "set dyno target minus"]), QUANTITY, opt("f1", QUANTITY), QUANTITY).map(
        lambda t: f"{t[0]} f0 {t[1]}{t[2]} f2 {t[3]}"),
    st.tuples(QUANTITY, QUANTITY, QUANTITY).map(lambda t: f"check prediction within {t[0]} from {t[1]} to {t[2]}"),
)
UNTIL = st.one_of(st.just("band_time within tolerance"), CONDITION,
                  st.tuples(st.sampled_from(["precision", "force_error", "band_error", "coastdowns"]),
                            st.sampled_from(["<", "<="]), QUANTITY).map(" ".join))


@st.composite
def generated_sequence(draw) -> str:
    head = []
    if draw(st.booleans()):
        head.append('sequence "generated"')
    head.append("vehicle " + draw(st.sampled_from(STRINGS[:3] + ['"nothere.toml"', LONG_NAME, "none"])))
    if draw(st.integers(0, 4)) == 0:
        head.append("control " + draw(st.sampled_from(["force", "speed"])))
    if draw(st.booleans()):
        head.append("bench " + draw(st.sampled_from(["single_roller_2wd", "no_such_bench", '"nothere.toml"',
                                                      LONG_NAME])))
    if draw(st.booleans()):
        head.append(f"timestep {draw(QUANTITY)}")
    if draw(st.booleans()):
        head.append(f"record at {draw(QUANTITY)}")
    if draw(st.booleans()):
        head.append(f"seed {draw(st.integers(0, 10**30))}")
    body = []
    for k in range(draw(st.integers(0, 3))):
        timeout = draw(TIMEOUT)
        body.append(f"step {draw(st.sampled_from(['a', 'b', 's' + str(k)]))}{timeout}:")
        for s in draw(st.lists(STATEMENT, min_size=1, max_size=5)):
            if draw(st.integers(0, 5)) == 0 and not s.startswith("check"):
                body.append(f"    repeat {draw(st.integers(0, 3))}:")
                body.append(f"        {s}")
            elif draw(st.integers(0, 8)) == 0 and not s.startswith("check"):
                body.append(f"    repeat until {draw(UNTIL)} at most {draw(st.integers(0, 5))}:")
                body.append(f"        {s}")
            else:
                body.append(f"    {s}")
    if draw(st.booleans()):
        body.append("monitor:")
        for c in draw(st.lists(CONDITION, min_size=1, max_size=2)):
            body.append(f"    {c} else {draw(st.sampled_from(['stop', 'warn']))}")
    return "\n".join(head + body) + "\n"


token_soup = st.lists(st.sampled_from(VOCAB + ["\n", "\n    ", "\n        ", "\n  "]), max_size=40).map(" ".join)


# ---- sequences ----------------------------------------------------------------------------------
@settings(max_examples=1200, **FAST)
@given(mutated(SEEDS, VOCAB))
def test_mutated_sequences_are_accepted_or_reported(text):
    check_text(text)


@settings(max_examples=600, **FAST)
@given(generated_sequence())
def test_generated_sequences_are_accepted_or_reported(text):
    check_text(text)


@settings(max_examples=600, **FAST)
@given(st.one_of(token_soup, token_soup.map(lambda body: 'vehicle "../vehicles/sedan_1600.toml"\n' + body),
                 st.text(max_size=200)))
def test_random_text_is_accepted_or_reported(text):
    check_text(text)


# ---- vehicle and bench files ----------------------------------------------------------------------
def toml_value() -> st.SearchStrategy[str]:
    def float_text(x: float) -> str:
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    return st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(float_text),
        st.floats(-10, 10).map(float_text),
        st.integers(-10**30, 10**30).map(str),
        st.sampled_from(["0", "-5", "0.0", "-0.0", "1e400", "true", "false", '"x"', '""', "[]", "[1.0, -1.0]",
                         "[nan]", '["a"]', "[[1]]", "{}", "{ a = 1 }", "1979-05-27", "07:32:00", "0x1F", "1_000",
                         "+inf", "'lit'", '"""multi\nline"""', "[3.0, 2.0, 0.0]", "[" + ", ".join(["1.0"] * 13) + "]"]),
    )


TOML_KEYS = ["name", "source", "mass", "test_mass_kg", "rotating_mass_kg", "road_load", "f0_N", "f1_N_per_kmh",
             "f2_N_per_kmh2", "wheels", "radius_m", "driven_axle_inertia_kg_m2", "on_rollers", "dyno", "set_f0_N",
             "gearbox", "ratios", "final_drive", "engine_drag_torque_Nm", "roller", "machine", "speed_limit_kmh",
             "kind", "load_cell", "calibration", "parasitic_loss", "encoder_delay_steps", "x", "mass.test_mass_kg",
             "powertrain", "type", "brakes", "driver", "engine", "powertrain.engine", "idle_rpm", "max_force_N"]


@st.composite
def mutated_toml(draw, seeds: list[str]) -> str:
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, 4))):
        lines = text.split("\n")
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        op = draw(st.sampled_from(["value", "value", "value", "key", "del_line", "dup_line", "swap_line",
                                   "new_line", "new_table", "chars"]))
        line = lines[i] if lines else ""
        kv = re.match(r"^(\s*)([^=\[#]+?)(\s*=\s*)(.*)$", line)
        if op == "value" and kv:
            lines[i] = kv.group(1) + kv.group(2) + kv.group(3) + draw(toml_value())
        elif op == "key" and kv:
            key = kv.group(2)
            how = draw(st.sampled_from(["drop", "double", "swap", "other"]))
            k = draw(st.integers(0, max(0, len(key) - 2)))
            if how == "drop":
                key = key[:k] + key[k + 1:]
            elif how == "double":
                key = key[:k] + key[k:k + 1] + key[k:]
            elif how == "swap" and len(key) > 1:
                key = key[:k] + key[k + 1] + key[k] + key[k + 2:]
            else:
                key = draw(st.sampled_from(TOML_KEYS))
            lines[i] = kv.group(1) + (key or "k") + kv.group(3) + kv.group(4)
        elif op == "del_line" and lines:
            del lines[i]
        elif op == "dup_line" and lines:
            lines.insert(i, lines[i])
        elif op == "swap_line" and lines:
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "new_line":
            lines.insert(i, f"{draw(st.sampled_from(TOML_KEYS))} = {draw(toml_value())}")
        elif op == "new_table":
            lines.insert(i, "[" + draw(st.sampled_from(TOML_KEYS + ["mass.x", "gearbox", '"mass"', "a.b.c"])) + "]")
        else:
            text = "\n".join(lines)
            p = draw(st.integers(0, max(0, len(text) - 1)))
            text = text[:p] + draw(st.text(max_size=4)) + text[p + draw(st.integers(0, 4)):]
            continue
        text = "\n".join(lines)
    return text


# the seeds run on the single-axle bench: all-wheel-drive vehicles (which need a 4x4) are left out
VEHICLE_TEXTS = [t for t in (p.read_text(encoding="utf-8") for p in sorted(VEHICLES.glob("*.toml")))
                 if 'driven_axle = "both"' not in t]
BENCH_TEXT = BENCH.read_text(encoding="utf-8")


def check_files(folder: Path, vehicle_text: str | None, bench_text: str | None) -> Plan | None:
    seq = folder / "seq.mnv"
    vehicle = folder / "veh.toml"
    bench = folder / "bench.toml"
    vehicle.write_text(vehicle_text if vehicle_text is not None else VEHICLE_TEXTS[0], encoding="utf-8")
    bench.write_text(bench_text if bench_text is not None else BENCH_TEXT, encoding="utf-8")
    seq.write_text(RICHER.replace('"../vehicles/compact_1l0_mt.toml"', '"veh.toml"')
                   .replace("bench single_roller_2wd", 'bench "bench.toml"')
                   .replace("    shift to gear 2\n", ""),  # a vehicle without a gearbox must be able to pass too
                   encoding="utf-8")
    with time_limit():
        try:
            plan = check_sequence(seq, lab=Lab(benches=(str(folder),)))  # the bench file is the lab's
        except Exception as err:  # noqa: BLE001
            assert_reported(err, {str(seq), str(vehicle), str(bench)})
            return None
    assert plan.vehicle.effective_mass_kg > 100.0
    return plan


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.mark.parametrize("vehicle", range(len(VEHICLE_TEXTS)))
def test_unmutated_files_pass(folder, vehicle):
    """The seeds themselves pass, so the mutations start from something the checker accepts."""
    assert check_files(folder, VEHICLE_TEXTS[vehicle], None) is not None
    assert check_files(folder, None, BENCH_TEXT) is not None
    for text in SEEDS:
        assert check_text(text) is not None


@settings(max_examples=700, **FAST)
@given(vehicle=mutated_toml(VEHICLE_TEXTS))
def test_mutated_vehicle_files_are_accepted_or_reported(folder, vehicle):
    check_files(folder, vehicle, None)


@settings(max_examples=300, **FAST)
@given(bench=mutated_toml([BENCH_TEXT]))
def test_mutated_bench_files_are_accepted_or_reported(folder, bench):
    check_files(folder, None, bench)
