"""The speed-window rules and the SAE J2951 indices on hand-made traces."""

from __future__ import annotations

import numpy as np
import pytest

from maneuver.analysis import trace as tr

MPH = 0.44704


def _cruise(seconds=60.0, kmh=60.0):
    t = np.arange(0, seconds + 1e-9, 0.1)
    return t, np.full_like(t, kmh / 3.6)


@pytest.mark.parametrize("duration_s, violations", [(1.5, 0), (1.9, 0), (2.0, 1), (2.5, 1)])
def test_epa_window_allows_excursions_under_2_s(duration_s, violations):
    t, target = _cruise()
    driven = target.copy()
    bad = (t >= 20.0) & (t < 20.0 + duration_s - 1e-9)
    driven[bad] += 2.5 * MPH
    found = tr.epa_window(t, target, driven)
    assert len(found) == violations
    if violations:
        v = found[0]
        assert v.side == "high" and v.start_s == pytest.approx(20.0)
        assert v.duration_s == pytest.approx(duration_s)
        assert v.worst_kmh == pytest.approx(0.5 * MPH * 3.6)


def test_epa_window_uses_plus_minus_one_second_of_the_trace():
    # a target step from 50 to 60 km/h at t = 30 s: driving 60 km/h from t = 29 s is inside the window
    t = np.arange(0, 60, 0.1)
    target = np.where(t < 30, 50 / 3.6, 60 / 3.6)
    driven = np.where(t < 29, 50 / 3.6, 60 / 3.6 + 1.9 * MPH)
    assert tr.epa_window(t, target, driven) == []
    early = np.where(t < 27, 50 / 3.6, 60 / 3.6)
    assert len(tr.epa_window(t, target, early)) == 1


def test_epa_window_excuses_slow_at_full_power():
    t, target = _cruise()
    driven = target.copy()
    slow = (t >= 10) & (t < 20)
    driven[slow] -= 5 / 3.6
    assert len(tr.epa_window(t, target, driven)) == 1
    assert tr.epa_window(t, target, driven, full_pedal=slow) == []
    assert len(tr.wltp_window(t, target, driven, full_pedal=slow)) == 1  # WLTP excuses nothing


def test_wltp_window_counts_every_excursion():
    t, target = _cruise()
    driven = target.copy()
    driven[100:103] += 2.5 / 3.6
    v = tr.wltp_window(t, target, driven)
    assert len(v) == 1 and v[0].duration_s == pytest.approx(0.3)


def _cycle():
    t = np.arange(0, 200, 0.1)
    v = np.clip(np.sin(t / 200 * 2 * np.pi * 3) * 20 + 15, 0, None)  # accelerations, stops, cruise
    return t, v


RL = (120.0, 0.5, 0.4)  # N, N/(m/s), N/(m/s)^2
ETW = 1500.0


def test_j2951_of_a_trace_driven_exactly_is_zero():
    _, v = _cycle()
    j = tr.j2951(v, v.copy(), RL, ETW)
    for k in ("er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct", "rmsse_kmh"):
        assert getattr(j, k) == pytest.approx(0.0, abs=1e-12), k


def _smooth_twice(x):
    for _ in range(2):
        y = np.zeros_like(x)
        for i in range(2, len(x) - 2):
            y[i] = x[i - 2:i + 3].mean()
        x = y
    return x


def _reference_pair(target, driven):
    """docs/physics.md TR-1..3 (the J2951 indices) steps 2-3, written out as REVS_SAEJ2951.m has them: both traces smoothed,
    then both zeroed where the *driven* speed is at or below 0.03 m/s."""
    vt, vd = _smooth_twice(np.asarray(target, float)), _smooth_twice(np.asarray(driven, float))
    still = vd <= 0.03
    vd[still] = 0
    vt[still] = 0
    return vt, vd


def _reference_terms(v):
    """Steps 4-8 of docs/physics.md TR-1..3 on one processed trace, independently of the code."""
    a = np.zeros_like(v)
    a[1:-1] = (v[2:] - v[:-2]) / 0.2
    d = v * 0.1
    f_rl = np.where(v > 0, RL[0] + RL[1] * v + RL[2] * v * v, 0.0)
    f_i = 1.015 * ETW * a
    return (np.sum(np.maximum(0, f_rl + f_i) * d), d.sum(), 0.1 * np.abs(a).sum(),
            np.sum(f_i[f_i >= 0] * d[f_i >= 0]), v)


def test_j2951_of_a_trace_scaled_by_1_02_is_what_the_formulas_give():
    _, v = _cycle()
    j = tr.j2951(v, 1.02 * v, RL, ETW)
    vt, vd = _reference_pair(v, 1.02 * v)
    ce_t, d_t, asc_t, iw_t, vt = _reference_terms(vt)
    ce_d, d_d, asc_d, iw_d, vd = _reference_terms(vd)
    er = 100 * (ce_d - ce_t) / ce_t
    dr = 100 * (d_d - d_t) / d_t
    assert j.dr_pct == pytest.approx(dr, rel=1e-9) and dr == pytest.approx(2.0, abs=0.01)
    assert j.er_pct == pytest.approx(er, rel=1e-9)
    assert j.eer_pct == pytest.approx(100 * (1 - (1 + dr / 100) / (1 + er / 100)), rel=1e-9)
    assert j.ascr_pct == pytest.approx(100 * (asc_d - asc_t) / asc_t, rel=1e-9)
    assert j.ascr_pct == pytest.approx(2.0, abs=0.01)
    # inertial work scales with a * d, both 1.02 times larger
    assert j.iwr_pct == pytest.approx(100 * (iw_d - iw_t) / iw_t, rel=1e-9)
    assert j.iwr_pct == pytest.approx(100 * (1.02**2 - 1), abs=0.02)
    assert j.rmsse_kmh == pytest.approx(np.sqrt(np.mean((vd - vt) ** 2)) * 3.6, rel=1e-9)


def _lagged(lag_s):
    t, v = _cycle()
    return v, np.interp(t - lag_s, t, v)  # a driver who follows the trace late


def test_j2951_zeroes_the_target_where_the_driven_speed_stands():
    """EPA's mask (REVS_SAEJ2951.m: Vt(Vd<=0.03)=0): while the late driver still stands, the target's
    samples count as standstill too, so its distance and energy come out smaller than its own."""
    target, driven = _lagged(2.5)
    j = tr.j2951(target, driven, RL, ETW)
    vt, vd = _reference_pair(target, driven)
    ce_t, d_t, asc_t, iw_t, _ = _reference_terms(vt)
    ce_d, d_d, asc_d, iw_d, _ = _reference_terms(vd)
    assert j.dr_pct == pytest.approx(100 * (d_d - d_t) / d_t, rel=1e-9)
    assert j.er_pct == pytest.approx(100 * (ce_d - ce_t) / ce_t, rel=1e-9)
    assert j.ascr_pct == pytest.approx(100 * (asc_d - asc_t) / asc_t, rel=1e-9)
    assert j.iwr_pct == pytest.approx(100 * (iw_d - iw_t) / iw_t, rel=1e-9)
    assert j.rmsse_kmh == pytest.approx(np.sqrt(np.mean((vd - vt) ** 2)) * 3.6, rel=1e-9)
    # the mask really removed target samples the target's own speed would have kept
    own = _smooth_twice(np.asarray(target, float))
    assert np.any((own > 0.03) & (vt == 0.0))


def test_j2951_each_trace_by_its_own_speed_is_the_named_other_form():
    target, driven = _lagged(2.5)
    epa = tr.j2951(target, driven, RL, ETW)
    each = tr.j2951(target, driven, RL, ETW, zero_mask="each")
    vt, vd = _smooth_twice(np.asarray(target, float)), _smooth_twice(np.asarray(driven, float))
    vt[vt <= 0.03] = 0
    vd[vd <= 0.03] = 0
    d_t, d_d = _reference_terms(vt)[1], _reference_terms(vd)[1]
    assert each.dr_pct == pytest.approx(100 * (d_d - d_t) / d_t, rel=1e-9)
    assert epa.dr_pct > each.dr_pct  # EPA's target lost the distance it covered while the car stood
    with pytest.raises(ValueError, match="zero mask"):
        tr.j2951(target, driven, RL, ETW, zero_mask="target")
