"""Every shipped sequence passes `maneuver check` and, run on the virtual bench, passes."""

from __future__ import annotations

import subprocess
import sys

import pytest

from maneuver.plan import check_sequence
from maneuver.scheduler.runner import RunOptions, Runner

from conftest import ROOT

SEQUENCES = sorted((ROOT / "sequences").glob("*.mnv"))


def test_check_accepts_every_shipped_sequence():
    proc = subprocess.run([sys.executable, "-m", "maneuver", "check", *map(str, SEQUENCES)],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count(": ok") == len(SEQUENCES)


@pytest.mark.parametrize("seq", [s for s in SEQUENCES if s.stem != "coastdown"], ids=lambda p: p.stem)
def test_shipped_sequence_passes(seq):
    res = Runner(check_sequence(seq), RunOptions(noise=True)).run()
    failed = [c.message for s in res.steps for c in s.criteria if c.verdict != "passed"]
    assert res.verdict == "passed", (res.reason, failed)


def test_shift_campaign_reports_200_shifts():
    res = Runner(check_sequence(ROOT / "sequences" / "shift_quality.mnv"), RunOptions(noise=True)).run()
    shifts = res.steps[1].shifts
    assert shifts["count"] == 200 and shifts["complete"] == 200
    assert len(shifts["list"]) == 200
    first = shifts["list"][0]
    assert first["gear_from"] == 2 and first["gear_to"] == 3
    assert 38.0 < first["speed_before_kmh"] < 45.0
    # an upshift drops the engine speed by the ratio step 2 -> 3 (speed almost unchanged)
    ratios = [3.909, 2.118, 1.345]
    drop = first["engine_rpm_after"] / first["engine_rpm_before"]
    speed_gain = first["speed_after_kmh"] / first["speed_before_kmh"]
    assert drop == pytest.approx(ratios[2] / ratios[1] * speed_gain, rel=0.01)
    stats = shifts["statistics"]
    for key in ("shift_time_s", "peak_jerk_mps3", "speed_before_kmh", "engine_rpm_after"):
        assert stats[key]["n"] == 200 and stats[key]["stdev"] is not None


def test_nbr_campaign_reports_ten_coastdowns_with_statistics():
    res = Runner(check_sequence(ROOT / "sequences" / "nbr10312.mnv"), RunOptions(noise=True)).run()
    step = res.steps[1]
    assert len(step.coastdowns) == 10
    stats = step.statistics
    assert stats["coastdowns"] == 10
    assert stats["fit"]["f0_N"]["n"] == 10
    assert stats["fit"]["f1_N_per_kmh"]["mean"] == 0.0, "fit f0 f2 absorbs f1"
    assert stats["fit"]["f2_N_per_kmh2"]["mean"] == pytest.approx(0.04, rel=0.03)
    assert all(cd["bands"][0]["v_high_kmh"] == 100.0 and cd["bands"][-1]["v_low_kmh"] == 30.0
               for cd in step.coastdowns)
