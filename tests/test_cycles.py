"""Drive cycles: shipped files reproduce SOURCES.md, user traces load, bad traces are located."""

from __future__ import annotations

import numpy as np
import pytest

from maneuver import cycles
from maneuver.errors import ConfigFileError

# SOURCES.md: duration s, distance km, mean km/h, max km/h
SOURCES = {
    "HWFET": (765, 16.507, 77.68, 96.40),
    "UDDS": (1369, 11.990, 31.53, 91.25),
    "US06": (600, 12.888, 77.33, 129.23),
    "WLTC3b": (1800, 23.266, 46.53, 131.30),
    "NEDC": (1180, 11.013, 33.60, 120.00),
}


@pytest.mark.parametrize("name", SOURCES)
def test_shipped_cycle_matches_sources(name):
    duration, distance, mean, vmax = SOURCES[name]
    tr = cycles.shipped(name)
    assert tr.duration_s == duration
    assert tr.distance_m / 1000 == pytest.approx(distance, abs=0.0005)
    assert tr.mean_kmh == pytest.approx(mean, abs=0.005)
    assert tr.max_kmh == pytest.approx(vmax, abs=0.005)


def test_wltc_phases_add_up_to_the_cycle():
    phases = cycles.phases_of("WLTC3b")
    assert list(phases) == ["low", "medium", "high", "extra_high"]
    whole = cycles.shipped("WLTC3b")
    parts = [whole.phase(a, b, n) for n, (a, b) in phases.items()]
    assert sum(p.duration_s for p in parts) == whole.duration_s
    assert sum(p.distance_m for p in parts) == pytest.approx(whole.distance_m, rel=1e-12)
    assert parts[3].max_kmh == pytest.approx(131.3)


def test_repeat_concatenates():
    hw = cycles.shipped("HWFET")
    two = hw.repeated(2)
    assert two.duration_s == 2 * hw.duration_s
    assert two.distance_m == pytest.approx(2 * hw.distance_m)


def test_user_trace_in_mph_with_gears(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("time_s,speed_mph,gear\n0,0,0\n10,10,1\n20,20,2\n")
    tr = cycles.load(p)
    assert np.allclose(tr.speed_mps, [0, 4.4704, 8.9408])
    assert tr.gear.tolist() == [0, 1, 2]


@pytest.mark.parametrize("text, line, msg", [
    ("t,v\n0,0\n", 1, "needs a header"),
    ("time_s,speed_kmh\n0,0\n1,x\n", 3, "not a number"),
    ("time_s,speed_kmh\n0,0\n0,5\n", 3, "time must increase"),
    ("time_s,speed_kmh\n0,0\n1,-5\n", 3, "zero or positive"),
])
def test_bad_user_trace_is_located(tmp_path, text, line, msg):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ConfigFileError) as e:
        cycles.load(p)
    assert e.value.span.line == line and msg in e.value.message
    assert e.value.render().startswith(f"{p}:{line}:")
