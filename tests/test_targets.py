"""Targets: damping/natural frequency formulas, target combinations, z mapping."""

from __future__ import annotations

import cmath
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from maglev_design.errors import DesignError
from maglev_design.synthesis.targets import (
    damping_from_overshoot,
    design_target,
    dominant_poles,
    natural_frequency,
    overshoot_from_damping,
    to_z,
)


# -- ESPE numbers (DIGEST ESPE "Targets", PD and PID; thesis ch. 3.2.2, 3.2.3, annexes A, B) ----
def test_espe_pd_target():
    t = design_target(overshoot=0.8, settling_time=0.7)
    assert t.zeta == pytest.approx(0.0709, abs=5e-5)
    assert t.wn == pytest.approx(92.75, abs=5e-3)  # thesis prints 92.7
    assert t.poles[0] == pytest.approx(complex(-6.57, 92.52), abs=5e-3)
    assert t.poles[1] == t.poles[0].conjugate()
    assert t.plane == "s" and t.settling_constant == 4.6


def test_espe_pid_target():
    t = design_target(overshoot=0.963, settling_time=3.0)
    assert t.zeta == pytest.approx(0.012, abs=5e-5)
    assert t.wn == pytest.approx(127.78, abs=5e-3)
    assert t.poles[0] == pytest.approx(complex(-1.533, 127.77), abs=5e-3)


def test_espe_pid_z_target():
    # thesis ch. 3.3.1: z = e^(pT) = 0.9903 ± j0.1272 at T = 1 ms
    tz = to_z(design_target(overshoot=0.963, settling_time=3.0), 1e-3)
    assert tz.plane == "z" and tz.dt == 1e-3
    assert tz.poles[0] == pytest.approx(complex(0.9903, 0.1272), abs=5e-5)
    assert tz.poles[1] == pytest.approx(complex(0.9903, -0.1272), abs=5e-5)


def test_state_feedback_target_slip():
    # DIGEST known slip: ch. 3.4.1 prints -1.533 ± j215.87; MP 80 %, Ts 0.3 s gives -15.33 ± j215.88
    t = design_target(overshoot=0.8, settling_time=0.3)
    assert t.wn == pytest.approx(216.42, abs=5e-3)
    assert t.poles[0] == pytest.approx(complex(-15.33, 215.88), abs=1e-2)  # 215.875


def test_printed_ec_3_4_is_wrong():
    # Ec. 3.4 as printed (ln² / sqrt(π² + ln²)) does not give the thesis's own 0.0709
    log_mp = math.log(0.8)
    printed = log_mp**2 / math.sqrt(math.pi**2 + log_mp**2)
    assert printed == pytest.approx(0.0158, abs=1e-4)
    assert damping_from_overshoot(0.8) == pytest.approx(0.0709, abs=5e-5)


# -- combinations ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs",
    [
        {"overshoot": 0.8, "settling_time": 0.7},
        {
            "zeta": damping_from_overshoot(0.8),
            "wn": natural_frequency(damping_from_overshoot(0.8), 0.7),
        },
        {"zeta": damping_from_overshoot(0.8), "settling_time": 0.7},
        {"overshoot": 0.8, "wn": natural_frequency(damping_from_overshoot(0.8), 0.7)},
        {
            "poles": [
                dominant_poles(
                    damping_from_overshoot(0.8), natural_frequency(damping_from_overshoot(0.8), 0.7)
                )[0]
            ]
        },
        {"overshoot": 0.8, "settling_time": 0.7, "zeta": damping_from_overshoot(0.8)},
    ],
)
def test_every_combination_gives_the_same_poles(kwargs):
    reference = design_target(overshoot=0.8, settling_time=0.7)
    t = design_target(**kwargs)
    assert t.poles[0] == pytest.approx(reference.poles[0], rel=1e-9)
    assert t.poles[1] == pytest.approx(reference.poles[1], rel=1e-9)
    assert t.zeta == pytest.approx(reference.zeta, rel=1e-9)
    assert t.wn == pytest.approx(reference.wn, rel=1e-9)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({}, "damping figure"),
        ({"overshoot": 0.8}, "speed figure"),
        ({"settling_time": 0.7}, "damping figure"),
        ({"overshoot": 0.8, "zeta": 0.3, "settling_time": 1.0}, "inconsistent"),
        ({"zeta": 0.5, "wn": 10.0, "settling_time": 5.0}, "inconsistent"),
        ({"overshoot": 80, "settling_time": 0.7}, "fraction"),
        ({"zeta": 1.2, "wn": 3.0}, "underdamped"),
        ({"zeta": 0.5, "wn": -3.0}, "positive"),
        ({"poles": [-1 + 1j], "zeta": 0.5}, "not both"),
        ({"poles": [1 + 1j]}, "left half plane"),
        ({"poles": [-1 + 1j, -2 - 1j]}, "conjugate"),
        ({"zeta": 0.5, "wn": 10.0, "rise_time": 1.0 / 10}, "rise time"),
    ],
)
def test_bad_targets_raise_design_error(kwargs, fragment):
    with pytest.raises(DesignError, match=fragment):
        design_target(**kwargs)


def test_rise_time_met():
    t = design_target(zeta=0.5, wn=20.0, rise_time=0.1)  # needs wn >= 18
    assert t.wn == 20.0


def test_to_z_needs_positive_dt_and_s_plane():
    t = design_target(zeta=0.5, wn=10.0)
    with pytest.raises(DesignError):
        to_z(t, 0.0)
    with pytest.raises(DesignError):
        to_z(to_z(t, 0.01), 0.01)


# -- properties ---------------------------------------------------------------------------------
@given(st.floats(min_value=1e-6, max_value=0.999))
def test_overshoot_round_trip(mp):
    zeta = damping_from_overshoot(mp)
    assert 0 < zeta < 1
    assert overshoot_from_damping(zeta) == pytest.approx(mp, rel=1e-9)


@given(st.floats(min_value=1e-3, max_value=0.999), st.floats(min_value=1e-3, max_value=1e4))
def test_dominant_poles_have_the_asked_zeta_and_wn(zeta, wn):
    p, q = dominant_poles(zeta, wn)
    assert abs(p) == pytest.approx(wn, rel=1e-9)
    assert -p.real / abs(p) == pytest.approx(zeta, rel=1e-9, abs=1e-12)
    assert q == p.conjugate() and p.imag > 0


@given(
    st.floats(min_value=1e-3, max_value=0.99),
    st.floats(min_value=1e-2, max_value=1e2),
    st.floats(min_value=1e-4, max_value=1e-2),
)
def test_to_z_is_exp_sT(zeta, wn, dt):
    t = design_target(zeta=zeta, wn=wn)
    tz = to_z(t, dt)
    for s, z in zip(t.poles, tz.poles, strict=True):
        assert z == pytest.approx(cmath.exp(s * dt), rel=1e-12)
        assert abs(z) < 1  # a stable s-plane target maps inside the unit circle


@given(st.floats(min_value=1e-3, max_value=0.99), st.floats(min_value=1e-2, max_value=1e3))
def test_settling_time_formula(zeta, ts):
    wn = natural_frequency(zeta, ts)
    assert zeta * wn * ts == pytest.approx(4.6, rel=1e-12)
