"""The compiled hot loop (setup.py, maneuver/hot_loop.py, docs/performance.md): it is the code that
runs, and it gives the same bytes as its own source run interpreted."""

from __future__ import annotations

import importlib.machinery
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import maneuver
from maneuver import hot_loop

ROOT = Path(__file__).resolve().parent.parent
VEHICLES = ROOT / "vehicles"
OUTPUTS = ("result.json", "recording.csv", "events.jsonl")

# a driven cycle at a 1 ms physics step for each kind of powertrain (the substep loop with clutch,
# converter and motor, the robot's shifts, brakes and regeneration), the dual load cell, the bench
# alone in force control, and the 4x4 bench
RUNS = {
    "manual": ("hwfet.mnv", VEHICLES / "compact_1l0_mt.toml", ["--physics-step", "1ms"]),
    "automatic": ("hwfet.mnv", VEHICLES / "compact_1l0_at.toml", ["--physics-step", "1ms"]),
    "electric": ("hwfet.mnv", VEHICLES / "ev_compact.toml", ["--physics-step", "1ms"]),
    "shifts_by_rpm": (ROOT / "sequences" / "shift_quality.mnv", None, []),
    "dual_cell": (ROOT / "sequences" / "road_load_setting_van.mnv", None, []),
    "force_control": (ROOT / "sequences" / "calibrate_bench.mnv", None, []),
    # the 4x4 bench's per-roller substeps and the per-wheel road model (tyre law, implicit wheels),
    # on split friction and in a bend, at the default 1 ms physics step
    "mu_split": (ROOT / "sequences" / "mu_split.mnv", None, []),
    "cornering": (ROOT / "sequences" / "cornering.mnv", None, []),
}
HWFET = """sequence "HWFET"
bench single_roller_2wd
step drive:
    shift auto
    drive cycle HWFET
    check rmsse < 1 km/h
"""


def _compiler() -> bool:
    return shutil.which(os.environ.get("CC", "cc")) is not None


@pytest.mark.skipif(not _compiler(), reason="no C compiler here: the hot loop runs interpreted")
def test_the_hot_loop_runs_compiled_and_is_not_stale():
    interpreted = [m for m in hot_loop.MODULES if not hot_loop.is_compiled(m)]
    assert not interpreted, f"these run interpreted: {interpreted} (pip install -e . builds them)"
    assert hot_loop.stale() == [], "sources changed after they were compiled: pip install -e . again"


def test_a_source_newer_than_its_binary_is_stale(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    binary = pkg / f"mod{importlib.machinery.EXTENSION_SUFFIXES[0]}"
    binary.write_bytes(b"")  # found by its name, never loaded
    src = pkg / "mod.py"
    src.write_text("")
    os.utime(binary, (1000.0, 1000.0))
    os.utime(src, (1010.0, 1010.0))
    monkeypatch.setattr(hot_loop, "MODULES", ("pkg.mod",))
    monkeypatch.syspath_prepend(str(tmp_path))
    assert hot_loop.stale() == [str(src)]
    os.utime(src, (1001.0, 1001.0))  # written in the same moment, as a wheel's files are
    assert hot_loop.stale() == []


def test_a_module_is_stale_when_a_pxd_it_cimports_changed(tmp_path, monkeypatch):
    """A module is built from the .pxd files it cimports too, directly or through another."""
    pkg = tmp_path / "pkg_cimports"  # (not "pkg": the test above imported a package of that name)
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for mod in ("a", "b", "c"):
        (pkg / f"{mod}.py").write_text("")
        (pkg / f"{mod}{importlib.machinery.EXTENSION_SUFFIXES[0]}").write_bytes(b"")
    (pkg / "a.pxd").write_text("from pkg_cimports.b cimport thing\n")
    (pkg / "b.pxd").write_text("from pkg_cimports.c cimport other\n")
    (pkg / "c.pxd").write_text("")
    for f in pkg.iterdir():
        os.utime(f, (1000.0, 1000.0))
    monkeypatch.setattr(hot_loop, "MODULES", ("pkg_cimports.a", "pkg_cimports.b", "pkg_cimports.c"))
    monkeypatch.syspath_prepend(str(tmp_path))
    assert hot_loop.stale() == []
    os.utime(pkg / "c.pxd", (1010.0, 1010.0))  # a's and b's binaries are older than c.pxd, which they use
    assert hot_loop.stale() == [str(pkg / "c.pxd")]
    for mod in ("b", "c"):
        binary = pkg / f"{mod}{importlib.machinery.EXTENSION_SUFFIXES[0]}"
        os.utime(binary, (1011.0, 1011.0))
    assert hot_loop.stale() == [str(pkg / "c.pxd")]  # a's still is
    os.utime(pkg / f"a{importlib.machinery.EXTENSION_SUFFIXES[0]}", (1011.0, 1011.0))
    assert hot_loop.stale() == []


def _run(tmp_path: Path, name: str, pythonpath: str | None) -> Path:
    seq, vehicle, extra = RUNS[name]
    if isinstance(seq, str):
        (tmp_path / seq).write_text(HWFET)
        seq = tmp_path / seq
    out = tmp_path / ("interpreted" if pythonpath else "compiled") / name
    cmd = [sys.executable, "-m", "maneuver", "run", str(seq), "--out", str(out), "--quiet", "--no-realtime",
           *extra] + (["--vehicle", str(vehicle)] if vehicle else [])
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def interpreted_package(tmp_path_factory) -> str:
    """maneuver's sources without its compiled modules: what a machine without a C compiler runs."""
    root = tmp_path_factory.mktemp("interpreted")
    shutil.copytree(Path(maneuver.__file__).parent, root / "maneuver",
                    ignore=shutil.ignore_patterns("*.so", "*.pyd", "*.c", "__pycache__"))
    return str(root)


@pytest.mark.parametrize("name", RUNS)
def test_compiled_and_interpreted_give_the_same_bytes(name, tmp_path, interpreted_package):
    check = subprocess.run([sys.executable, "-c", "from maneuver import hot_loop; "
                            "print(sum(map(hot_loop.is_compiled, hot_loop.MODULES)))"],
                           env={**os.environ, "PYTHONPATH": interpreted_package}, capture_output=True, text=True)
    assert check.stdout.strip() == "0", check.stderr  # the copy really runs interpreted
    a = _run(tmp_path, name, None)
    b = _run(tmp_path, name, interpreted_package)
    for f in OUTPUTS:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f"{name}: {f} differs"
    assert b"passed" in (a / "result.json").read_bytes()


def test_a_bound_decides_as_the_comparison_it_stands_for():
    """The safety layer's and the speed limit's terms (record/reading.py Bound, compiled: C doubles)
    against the Python comparisons they replaced, on values a run can have and some it should not."""
    import math
    import random
    from types import SimpleNamespace

    from maneuver.record.reading import Bound, all_hold

    rng = random.Random(5)
    specials = [0.0, -0.0, math.nan, math.inf, -math.inf, 5e-324, 1e308, -1e308, 3, -3, 0, True, 2 ** 60]
    sig = SimpleNamespace(x=0.0)
    forms = [  # (scale, absolute) -> the old lambda's expression
        (3.6, False, lambda v: v * 3.6), (1.0, True, lambda v: abs(v)), (1.0, False, lambda v: v)]
    for _ in range(3000):
        v = rng.choice(specials) if rng.random() < 0.3 else rng.uniform(-300.0, 300.0)
        limit = rng.choice([0.0, 1.0, 72.0, 250.0, math.inf]) if rng.random() < 0.5 else rng.uniform(-10.0, 300.0)
        sig.x = v
        for scale, absolute, old in forms:
            b = Bound(sig, "x", limit, scale, absolute)
            assert b.holds() == (old(v) <= limit) == b(), (v, limit, scale, absolute)
            got, want = b.value(), old(v)
            assert (got, type(got)) == (want, type(want)) or (math.isnan(got) and math.isnan(want))
    for v, limit in ((2 ** 53 + 1, 2.0 ** 53), (10 ** 20 + 1, 1e20), (10 ** 400, math.inf), (-(10 ** 400), 0.0)):
        sig.x = v  # an int beyond a double's precision or range: compared as Python compares
        assert Bound(sig, "x", limit).holds() == (v <= limit)
        assert Bound(sig, "x", limit, 1.0, True).holds() == (abs(v) <= limit)
    never = Bound(sig, "x", -1.0)
    sig.x = 0.0
    calls = []
    assert not all_hold((Bound(sig, "x", 1.0), never, lambda: calls.append(1)))  # stops at the first that fails
    assert calls == [] and all_hold((Bound(sig, "x", 1.0), lambda: True)) and all_hold(())


def test_an_install_without_sources_runs_interpreted(tmp_path, interpreted_package):
    """A module shipped as a .pyc without its .py (compileall -b, a frozen app) is interpreted: it must
    not take itself for its compiled binary (tick.py's signal check, decimals.py's row)."""
    pkg = tmp_path / "pkg"
    shutil.copytree(interpreted_package, pkg)
    for mod in ("scheduler/tick.py", "record/decimals.py"):
        source = pkg / "maneuver" / mod
        subprocess.run([sys.executable, "-m", "compileall", "-q", "-b", str(source)], check=True)
        source.unlink()
    (tmp_path / "s.mnv").write_text(HWFET)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "maneuver", "run", str(tmp_path / "s.mnv"), "--out", str(out),
                           "--quiet", "--no-db", "--vehicle", str(ROOT / "vehicles" / "compact_1l0_mt.toml")],
                          env={**os.environ, "PYTHONPATH": str(pkg)}, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr + (out / "result.json").read_text()


def test_a_recording_rate_below_one_row_a_run_records_none_compiled_or_not(tmp_path):
    """`record at 1e-18 Hz` passes the checker; a row every 10**20 control steps is more than a run's
    C counter holds, so the runner takes it as never (K_NEVER), and the run goes on without rows."""
    seq = tmp_path / "rare.mnv"
    seq.write_text(f'vehicle "{ROOT / "vehicles" / "sedan_1600.toml"}"\nrecord at 1e-18 Hz\nstep a:\n'
                   '    shift neutral\n    accelerate to 20 km/h\n', encoding="utf-8")
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "maneuver", "run", str(seq), "--out", str(out), "--quiet", "--no-db"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "result.json").read_text())["files"]["recording_rows"] == 0


def test_a_comparison_and_a_max_bound_decide_as_python_compares():
    """A monitor's or an until's comparison (record/reading.py Comparison, compiled: C doubles where
    the signal and the limit are floats) and the per-wheel bench's speed limit (MaxBound) against the
    Python expressions they replaced, on floats, NaN, infinities, ints beyond a double and a gear."""
    import math
    import operator
    import random
    from types import SimpleNamespace

    from maneuver.record.reading import Comparison, MaxBound, all_hold

    rng = random.Random(7)
    ops = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}
    specials = [0.0, -0.0, math.nan, math.inf, -math.inf, 5e-324, 1e308, -1e308, 3, -3, 0, True, 2 ** 60, 2 ** 53 + 1]
    sig = SimpleNamespace(x=0.0, speeds=[0.0])
    for _ in range(3000):
        v = rng.choice(specials) if rng.random() < 0.3 else rng.uniform(-300.0, 300.0)
        limit = rng.choice([0.0, 1.0, 3, 2.0 ** 53, math.inf, math.nan]) if rng.random() < 0.5 else rng.uniform(-10, 300)
        sig.x = v
        for name, op in ops.items():
            for absolute in (False, True):
                want = bool(op(abs(v) if absolute else v, limit))
                c = Comparison(sig, "x", name, limit, absolute)
                assert c.holds() == c() == want, (v, name, limit, absolute)
        speeds = [rng.choice(specials) if rng.random() < 0.2 else rng.uniform(0.0, 60.0) for _ in range(4)]
        sig.speeds = speeds
        cap = rng.choice([2.0 ** 53, 1e300]) if rng.random() < 0.1 else rng.uniform(0.0, 60.0)
        assert MaxBound(sig, "speeds", cap).holds() == (max(speeds) <= cap), (speeds, cap)
    for speeds in ([2 ** 53 + 1], [10 ** 400], [3, 2.5]):  # ints: compared as Python compares, however large
        sig.speeds = speeds
        assert MaxBound(sig, "speeds", 2.0 ** 53).holds() == (max(speeds) <= 2.0 ** 53)
    sig.x = 1.0
    calls = []
    assert not all_hold((Comparison(sig, "x", "<", 2.0), Comparison(sig, "x", ">", 2.0), lambda: calls.append(1)))
    assert calls == [] and all_hold((Comparison(sig, "x", "<=", 1.0), MaxBound(sig, "speeds", math.inf)))


def test_a_load_cell_rounds_as_python_rounds():
    """The load cell's resolution (bench/load_cell.py, compiled: C doubles, no integer object) against
    the expression it replaced, round(x / res) * res: halves to even, negative zero, beyond 2**52, and
    Python's own error on NaN."""
    import math
    import random
    import struct

    import numpy as np

    from maneuver.bench.load_cell import _Cell, _round_even

    rng = random.Random(11)
    ys = [0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, -0.49999999999999994, 0.0, -0.0, 5e-324,
          -5e-324, 2.0 ** 52 + 1, 4503599627370495.5, -4503599627370495.5, 2.0 ** 53, -1e300]
    ys += [rng.uniform(-1e4, 1e4) for _ in range(20000)] + [rng.randint(-10 ** 6, 10 ** 6) / 2 for _ in range(20000)]
    ys += [y for y in (struct.unpack("d", struct.pack("Q", rng.getrandbits(64)))[0] for _ in range(20000))
           if math.isfinite(y)]
    for y in ys:
        want = float(round(y))
        got = _round_even(y)
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), y
    cell = _Cell(0.0, 0.5, 1e9, np.random.default_rng(0))  # no noise: the reading is the force, resolved
    for f in (-0.0, 0.25, 0.75, -0.25, -0.75, 1234.5678, -3.0):
        got, want = cell.read(f), round(f / 0.5) * 0.5
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), f
    with pytest.raises(ValueError):
        cell.read(math.nan)


@pytest.mark.skipif(not hot_loop.is_compiled("maneuver.sim.car"), reason="interpreted: Python checks every index")
def test_the_arrays_the_compiled_step_indexes_unchecked_cannot_be_replaced():
    """The car's, the 4x4 rollers' and the single roller's arrays, indexed without bounds checks when
    compiled, are readonly: a Python caller cannot swap in a shorter one (a crash, where the interpreted
    code raises IndexError)."""
    from array import array

    from maneuver.bench.load_cell import LoadCell
    from maneuver.bench.virtual import Roller
    from maneuver.bench.virtual4 import Rollers
    from maneuver.params.bench import LoadCell as LoadCellParams
    from maneuver.params.vehicle import load_vehicle
    from maneuver.sim.car import FourWheelCar

    car = FourWheelCar(load_vehicle(VEHICLES / "awd_suv_ev.toml"))
    cell = LoadCell(LoadCellParams(noise_N=0.0, resolution_N=0.1, range_N=9000.0), None, noise=False)
    rollers = Rollers([[0], [1], [2], [3]], [0, 1, 2, 3], [True] * 4, 1000.0, 0.0, 0.0, 0.0, 1.0, 1.0, 9000.0,
                      [cell] * 4)
    roller = Roller(1000.0, 0.0, 0.0, 0.0, 1.0, 1.0, 9000.0, 1, cell)
    for obj, names in ((car, ("own_loss_N", "brake_N")), (rollers, ("v", "tyre", "hold", "g_wheels", "n")),
                       (roller, ("history", "hn", "hi"))):
        for name in names:
            with pytest.raises(AttributeError, match="not writable"):
                setattr(obj, name, array("d", [0.0]) if name not in ("n", "hn", "hi") else 99)


def test_the_signal_record_holds_every_live_signal_compiled_or_not():
    """record/signals.py compiled is a C struct (signals.pxd): each live signal a sequence can name has
    its slot there, a float one reads back as a float and a gear as an int, and a misspelt name is
    refused as by the interpreted record's __slots__."""
    from maneuver.model.signals import SIGNALS
    from maneuver.record.signals import Signals

    sig = Signals()
    for info in SIGNALS.values():
        value = 3 if info.attr == "gear" else 0.25
        setattr(sig, info.attr, value)
        assert (getattr(sig, info.attr), type(getattr(sig, info.attr))) == (value, type(value)), info.attr
    with pytest.raises(AttributeError):
        sig.speed_kmh = 1.0
