"""Issue 15: no input may raise anything but maneuver's located errors, or hang.

Every kind of file a user writes goes through the code that reads it, mutated with the grammar in
mind (not only random bytes): sequences (nesting beyond MAX_NESTING, lines beyond MAX_LINE_CHARS,
steps beyond MAX_STEPS, numbers that overflow), vehicle and bench files and matrices (deep arrays,
long arrays, non-finite numbers, misspelt keys and globs), drive traces and road profiles (CSV
oddities: stray quotes, fields over csv's limit, NULs, inf and nan). Each example either passes or
raises a SourceError / SourceErrors at path:line:col; anything else, or an example that runs for
more than PER_EXAMPLE_S, fails.

The default run tries a few hundred inputs with a fixed seed; `pytest --fuzz-long` tries more than
10,000, and `python benchmarks/fuzz_inputs.py` prints what they gave (docs/robustness.md).
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from maneuver.cycles import parse_csv

from maneuver.limits import MAX_ARRAY_ITEMS, MAX_LINE_CHARS, MAX_NESTING, MAX_STEPS
from maneuver.params.lab import Lab
from maneuver.regress import batch as b
from maneuver.regress.matrix import load_matrix
from maneuver.sim import road_profile

from test_fuzz_check import (BENCH_TEXT, FAST, SEEDS, VEHICLE_TEXTS, VOCAB, ExampleTimeout, assert_reported,
                             check_files, check_text, mutated, mutated_toml, time_limit)

ROOT = Path(__file__).resolve().parent.parent
LONG = bool(os.environ.get("MANEUVER_FUZZ_LONG"))  # set by conftest's --fuzz-long
EXAMPLES = {"sequences": 60, "vehicles": 40, "benches": 30, "matrices": 40, "traces": 80, "profiles": 80}
if LONG:  # 12,500 in all
    EXAMPLES = {"sequences": 3000, "vehicles": 2000, "benches": 1000, "matrices": 1500, "traces": 2500,
                "profiles": 2500}

#: kind -> outcome -> count, for benchmarks/fuzz_inputs.py (written where MANEUVER_FUZZ_TALLY says)
TALLY: dict[str, Counter] = {k: Counter() for k in EXAMPLES}


def tried(kind: str, fn, *args):
    """Run one example and count what it gave: accepted, a clean (located) error, foreign, a hang."""
    try:
        result = fn(*args)
    except ExampleTimeout:
        TALLY[kind]["hangs"] += 1
        raise
    except AssertionError:
        TALLY[kind]["foreign"] += 1  # assert_reported refused what was raised
        raise
    TALLY[kind]["accepted" if result is not None else "clean errors"] += 1
    return result


@pytest.fixture(scope="module", autouse=True)
def tally():
    yield
    out = os.environ.get("MANEUVER_FUZZ_TALLY")
    if out:
        Path(out).write_text(json.dumps({k: dict(v) for k, v in TALLY.items()}, indent=1, sort_keys=True))


# ---- sequences: the shapes that reach the limits ------------------------------------------------
@st.composite
def limit_shaped_sequence(draw) -> str:
    """A sequence near or past a limit of its shape: nesting, line length, steps, a long vary list."""
    kind = draw(st.sampled_from(["nest", "nest_until", "line", "steps", "vary", "parens"]))
    head = 'vehicle "../vehicles/sedan_1600.toml"\n'
    if kind in ("nest", "nest_until"):
        depth = draw(st.integers(0, MAX_NESTING + 20))
        opener = "repeat 2:" if kind == "nest" else "repeat until speed < 5 km/h at most 2:"
        body = "".join("    " * (i + 1) + opener + "\n" for i in range(depth))
        return head + "step a:\n" + body + "    " * (depth + 1) + "wait 1 s\n"
    if kind == "line":
        n = draw(st.sampled_from([MAX_LINE_CHARS - 20, MAX_LINE_CHARS, MAX_LINE_CHARS + 1, 3 * MAX_LINE_CHARS]))
        filler = draw(st.sampled_from(["#", " ", "a", '"', "(", "1", "# \"", "km/h "]))
        where = draw(st.sampled_from(["    hold 50 km/h for 1 s ", "    hold 50 km/h", "    hold 50 ", "# "]))
        return head + "step a:\n" + where + (filler * n)[:n] + "\n"
    if kind == "steps":
        n = draw(st.sampled_from([1, MAX_STEPS, MAX_STEPS + 1]))
        return head + "".join(f"step s{i}:\n    wait 1 s\n" for i in range(n))
    if kind == "vary":
        n = draw(st.sampled_from([1, 100, MAX_ARRAY_ITEMS + 1]))
        values = ", \\\n    ".join(str(1500 + i % 50) for i in range(n))
        return head + f"vary test_mass_kg in [{values}]\nstep a:\n    wait 1 s\n"
    depth = draw(st.integers(0, MAX_NESTING + 10))
    return head + "step a:\n    coast until " + "(" * depth + "speed < 5 km/h" + ")" * depth + "\n"


@settings(max_examples=EXAMPLES["sequences"], **FAST)
@given(st.one_of(mutated(SEEDS, VOCAB), limit_shaped_sequence()))
def test_sequences_are_accepted_or_reported(text):
    tried("sequences", check_text, text)


# ---- vehicle and bench files: TOML at the limits -------------------------------------------------
@st.composite
def toml_at_limits(draw, seeds: list[str]) -> str:
    """A mutated TOML file, sometimes with a value at a limit of its shape."""
    text = draw(mutated_toml(seeds))
    lines = text.split("\n")
    i = draw(st.integers(0, max(0, len(lines) - 1)))
    op = draw(st.sampled_from(["none", "none", "deep", "long_array", "long_line", "non_finite", "dotted"]))
    if op == "deep":
        d = draw(st.integers(1, 3 * MAX_NESTING))
        lines.insert(i, "x = " + "[" * d + "1" + "]" * d)
    elif op == "long_array":
        n = draw(st.sampled_from([MAX_ARRAY_ITEMS, MAX_ARRAY_ITEMS + 1]))
        lines.insert(i, "ratios = [\n" + ",\n".join(["1.0"] * n) + "]")
    elif op == "long_line":
        lines.insert(i, "# " + draw(st.sampled_from(["[", "a", "#", '"'])) * draw(
            st.sampled_from([MAX_LINE_CHARS - 2, MAX_LINE_CHARS + 5])))
    elif op == "non_finite":
        lines = [line.replace("= ", "= " + draw(st.sampled_from(["inf", "-inf", "nan", "1e999"])) + " #", 1)
                 if "=" in line and draw(st.booleans()) else line for line in lines]
    elif op == "dotted":
        lines.insert(i, ".".join(["a"] * draw(st.integers(1, 3 * MAX_NESTING))) + " = 1")
    return "\n".join(lines)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz_inputs")


@settings(max_examples=EXAMPLES["vehicles"], **FAST)
@given(vehicle=toml_at_limits(VEHICLE_TEXTS))
def test_vehicle_files_are_accepted_or_reported(folder, vehicle):
    tried("vehicles", check_files, folder, vehicle, None)


@settings(max_examples=EXAMPLES["benches"], **FAST)
@given(bench=toml_at_limits([BENCH_TEXT]))
def test_bench_files_are_accepted_or_reported(folder, bench):
    tried("benches", check_files, folder, None, bench)


# ---- matrices ----------------------------------------------------------------------------------------
SEQ = ROOT / "sequences"
VEH = ROOT / "vehicles"
MATRICES = [
    f'name = "m"\n\n[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvehicles = ["{VEH}/sedan_1600.toml"]\n',
    f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\nvehicles = ["{VEH}/sedan_1600.toml"]\n'
    'vary = { test_mass_kg = [1500.0, 1600.0] }\n\n[tolerances]\ndefault = { rel_pct = 0.01, abs = 1e-6 }\n',
    f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\n'
    'sample = { n = 3, seed = 7, test_mass_kg = "normal(1600, 15)" }\nexclude = { "x*" = "why" }\n',
    f'[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\n\n[[runs]]\nsequences = ["{SEQ}/coastdown.mnv"]\n'
    f'vehicles = ["{VEH}/van_3300.toml"]\n',
]
MATRIX_VALUES = st.sampled_from([
    f'["{SEQ}/*.mnv"]', '["vehiches/*.toml"]', f'["{SEQ}/nothere.mnv"]', "[]", '["/"]', '"sequences"',
    '"normal(1600, 15)"', '"uniform(2, 1)"', '"normal(' + "1" * 5000 + 'x)"', "[inf]", "[nan, 1.0]", "1e999",
    "{ n = 0 }", "{ n = 200000, seed = 1, test_mass_kg = \"normal(1600, 15)\" }", "{ cd = [0.3, 0.3] }",
    "{ nosuch = [1.0] }", "{ rel_pct = -1 }", "{ abs = inf }", "-1", "0", "300"])


@st.composite
def mutated_matrix(draw) -> str:
    text = draw(toml_at_limits(MATRICES))
    if draw(st.booleans()):  # a matrix key given one of the values a matrix may (not) hold
        lines = text.split("\n")
        i = draw(st.integers(0, len(lines) - 1))
        key = draw(st.sampled_from(["sequences", "vehicles", "vary", "sample", "exclude", "bench", "seed",
                                    "workers", "default", "noise"]))
        lines.insert(i, f"{key} = {draw(MATRIX_VALUES)}")
        text = "\n".join(lines)
    return text


def check_matrix(folder: Path, text: str):
    path = folder / "regress.toml"
    path.write_text(text, encoding="utf-8")
    with time_limit():
        try:
            m, src = load_matrix(path)
            plan = b.expand(m, folder, str(path), src, lab=Lab(allow=(str(SEQ),)))  # the shipped sequences
        except Exception as err:  # noqa: BLE001 - the property is about which exceptions occur
            named = {str(path)} | {str(p) for p in SEQ.glob("*.mnv")} | {str(p) for p in VEH.glob("*.toml")}
            assert_reported(err, named)
            return None
    assert len(plan.order) == len(plan.specs) + len(plan.decided)
    return plan


@settings(max_examples=EXAMPLES["matrices"], **FAST)
@given(text=mutated_matrix())
def test_matrices_are_accepted_or_reported(folder, text):
    tried("matrices", check_matrix, folder, text)


# ---- traces and road profiles (CSV) ----------------------------------------------------------------
TRACE = "time_s,speed_kmh,gear\n0,0,0\n1,5.5,1\n2,12,1\n3,20,2\n4,20,2\n5,10,1\n6,0,0\n"
PROFILE = ("distance_m,grade_pct,bend_radius_m,surface\n0,0,0,dry_asphalt\n100,2.5,0,dry_asphalt\n"
           "250,-1,-150,wet_asphalt\n400,0,80,ice\n")
CELLS = st.sampled_from(["", " ", "0", "-0", "-1", "1e999", "-1e999", "inf", "-inf", "nan", "NaN", "1e-400",
                         "0x10", "1_0", "5,5", '"5"', '"', '""', '"a\nb"', "\x00", "\ufeff0", "\r", "1.2.3",
                         "dry_asphalt", "wet_asphalt", "ice", "snow", "lava", "9" * 400, '"' + "x" * 140_000 + '"',
                         '"' + "y\n" * 70_000 + '"'])


@st.composite
def mutated_csv(draw, seed: str) -> str:
    rows = [r.split(",") for r in seed.rstrip("\n").split("\n")]
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["cell", "cell", "cell", "del_row", "dup_row", "swap_row", "del_col", "header",
                                   "chars", "empty"]))
        i = draw(st.integers(0, len(rows) - 1)) if rows else 0
        if op == "cell" and rows and rows[i]:
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(CELLS)
        elif op == "del_row" and rows:
            del rows[i]
        elif op == "dup_row" and rows:
            rows.insert(i, list(rows[i]))
        elif op == "swap_row" and len(rows) > 1:
            j = draw(st.integers(0, len(rows) - 1))
            rows[i], rows[j] = rows[j], rows[i]
        elif op == "del_col" and rows and rows[i]:
            del rows[i][draw(st.integers(0, len(rows[i]) - 1))]
        elif op == "header" and rows:
            rows[0][draw(st.integers(0, len(rows[0]) - 1))] = draw(st.sampled_from(
                ["time_s", "speed_kmh", "speed_mph", "gear", "distance_m", "grade_pct", "bend_radius_m",
                 "surface", "time", "", "speed_kmh ", "distance_m,grade_pct"]))
        elif op == "empty":
            rows = []
    text = "\n".join(",".join(r) for r in rows) + draw(st.sampled_from(["\n", "", "\r\n", "\n\n"]))
    if draw(st.integers(0, 3)) == 0:
        p = draw(st.integers(0, max(0, len(text) - 1)))
        text = text[:p] + draw(st.text(max_size=4)) + text[p:]
    return text


def check_trace(text: str):
    with time_limit():
        try:
            trace = parse_csv(text, "trace.csv", "trace")
        except Exception as err:  # noqa: BLE001
            assert_reported(err, {"trace.csv"})
            return None
    assert np.all(np.isfinite(trace.time_s)) and np.all(np.isfinite(trace.speed_mps))
    assert np.all(np.diff(trace.time_s) > 0) and np.all(trace.speed_mps >= 0)
    return trace


def check_profile(folder: Path, text: str):
    path = folder / "profile.csv"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    with time_limit():
        try:
            prof = road_profile.load(path)
        except Exception as err:  # noqa: BLE001
            assert_reported(err, {str(path)})
            return None
    assert all(math.isfinite(x) for col in (prof.distance_m, prof.grade or (), prof.bend_radius_m or ()) for x in col)
    return prof


@settings(max_examples=EXAMPLES["traces"], **FAST)
@given(text=mutated_csv(TRACE))
def test_traces_are_accepted_or_reported(text):
    tried("traces", check_trace, text)


@settings(max_examples=EXAMPLES["profiles"], **FAST)
@given(text=mutated_csv(PROFILE))
def test_road_profiles_are_accepted_or_reported(folder, text):
    tried("profiles", check_profile, folder, text)


def test_the_seeds_pass(folder):
    """The mutations start from inputs that are accepted."""
    assert check_trace(TRACE) is not None and check_profile(folder, PROFILE) is not None
    for text in MATRICES:
        assert check_matrix(folder, text) is not None
