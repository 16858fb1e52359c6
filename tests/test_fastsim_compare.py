"""benchmarks/fastsim_compare.py: the cycle both tools drive, the derived sequence, FASTSim's sanity
check, and the install hint where FASTSim is missing. No timing is asserted (it is a benchmark)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maneuver import cycles
from maneuver.plan import check_sequence

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "benchmarks" / "fastsim_compare.py"


@pytest.fixture(scope="module")
def compare():
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        spec = importlib.util.spec_from_file_location("fastsim_compare", SCRIPT)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        yield mod
    finally:
        sys.path.remove(str(SCRIPT.parent))


def test_hwfet_is_resampled_to_1ms_by_linear_interpolation(compare):
    t, v, distance_m = compare.hwfet_at_1ms()
    trace = cycles.shipped("HWFET")
    assert len(t) == 765_001 and t[-1] == pytest.approx(765.0, abs=1e-9)
    assert np.diff(t) == pytest.approx(np.full(len(t) - 1, 0.001), abs=1e-9)
    assert v[::1000] == pytest.approx(trace.speed_mps, abs=1e-12)  # the 1 Hz samples kept
    assert v[3500] == pytest.approx((trace.speed_mps[3] + trace.speed_mps[4]) / 2, abs=1e-12)
    assert distance_m == pytest.approx(trace.distance_m, rel=1e-9)  # trapezoids of a straight line


def test_single_hwfet_sequence_is_the_warm_up_with_one_cycle(compare, tmp_path):
    path = compare.single_hwfet_sequence(tmp_path)
    text, warmup = path.read_text(), compare.WARMUP.read_text()
    assert "repeat" not in text and "repeat 2" in warmup
    assert text.count("\n") == warmup.count("\n")
    once = check_sequence(path, timestep_s=0.001, physics_step_s=0.001)
    twice = check_sequence(compare.WARMUP, timestep_s=0.001, physics_step_s=0.001)
    assert once.vehicle == twice.vehicle and once.bench_ref == twice.bench_ref
    assert [d.repeat for d in once.sequence.steps[0].body[1:]] == [1]
    assert twice.sequence.steps[0].body[1].repeat == 2
    assert once.sequence.steps[0].checks == twice.sequence.steps[0].checks


def test_an_insane_fastsim_result_stops_the_comparison(compare):
    ok = {"distance_m": 16472.5, "steps": 765_001}
    compare.check_fastsim(ok, 16506.5, 765_001)
    with pytest.raises(SystemExit, match="not sane"):
        compare.check_fastsim({**ok, "distance_m": 15000.0}, 16506.5, 765_001)
    with pytest.raises(SystemExit, match="not sane"):
        compare.check_fastsim({**ok, "steps": 1000}, 16506.5, 765_001)


def test_without_fastsim_it_says_how_to_install_it_and_exits_2():
    # sys.modules["fastsim"] = None is Python's own way to make an import fail
    code = (f"import sys, runpy; sys.modules['fastsim'] = None; sys.argv = [{str(SCRIPT)!r}]; "
            f"runpy.run_path({str(SCRIPT)!r}, run_name='__main__')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert "pip install -e '.[compare]'" in out.stderr
    assert "Traceback" not in out.stderr


def test_fastsim_drives_the_fusion_over_hwfet(compare):
    """On a 10 ms grid (76,501 steps, about a second), the same code path as the benchmark's."""
    fsim = pytest.importorskip("fastsim")
    trace = cycles.shipped("HWFET")
    t = np.arange(76_501) * 0.01
    v = np.interp(t, trace.time_s, trace.speed_mps)
    out = compare.FastSimHwfet(fsim, t, v).outcome(v)
    compare.check_fastsim(out, float(np.trapezoid(v, t)), len(t))
    assert out["missed_steps"] > 0 and out["first_miss_s"] is not None  # the Fusion falls behind on HWFET
    assert 0 < out["max_shortfall_kmh"] < 10
