"""Loop analysis: feedback sign, Nyquist counts, exact gain windows, margins, outer-loop limits, F.

The UNMdP 2022 loop is built by hand here (no spec): G_iL = (Kin/H0)/(1 + s L0/R_L) (eq. 3.55),
Gp(M) = -sqrt(30/M)·1.2013/(s² - 4900) (eq. 2.32, g = 9.8), H_estim = tau·kslope·H0/(1 + s/1000)
(eq. 4.47).  Reference numbers (digest, "Analog compensator (ch. 5)" and "Known slips"):

* inner window, text 15.7-35.5 dB (30 kg); exact 15.9-35.3 dB (30 kg) and 1.1-20.6 dB (1 kg);
* inner closed loop at 30 kg, K = 10: -304.3, -115.6, s² + 44.84 s + 2588, s² + 2352 s + 1.498e6;
* outer Kint limit: positive feedback ≈ 698 (text 669), negative 0.736 (text 0.74);
* Kint = 50: settling 0.6 s (30 kg), 0.74 s (1 kg), no overshoot; kp = -67.78, F = -1.015.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from maglev_design.lti import TransferFunction
from maglev_design.synthesis import loops
from maglev_design.synthesis.lead import lag_network, lead_network
from maglev_design.synthesis.loopdesign import step_response_figures

G_IL = TransferFunction((0.32 / 0.05333,), (0.01644 / 0.2, 1.0))
H = TransferFunction((0.025 * 194690 * 0.05333,), (1e-3, 1.0))
NET = lead_network(math.radians(65), 200.0, 2)
PRINTED = NET.rounded(3, 1)  # alpha 20.346, Wc 44.3, Wp 902.1 as the thesis computes with


def plant(M: float) -> TransferFunction:
    return TransferFunction((-1.2013 * math.sqrt(30 / M),), (1.0, 0.0, -4900.0))


def loop(M: float, net=NET) -> TransferFunction:
    return net.transfer_function(1.0) * G_IL * plant(M) * H


def db(x):
    return 20 * math.log10(x)


# -- gain windows ----------------------------------------------------------------------------------
def test_negative_feedback_cannot_be_stabilised():
    # thesis 5.1.1: with negative feedback no K > 0 encircles -1, Z = 1 -> switch to positive
    assert loops.gain_window(loop(30), -1).empty
    assert loops.gain_window(G_IL * plant(30) * H, -1).empty
    assert loops.gain_window(
        G_IL * plant(30) * H, +1
    ).empty  # and no plain gain works either (fig. 5.6)


@pytest.mark.parametrize(("M", "low", "high"), [(30, 15.9, 35.3), (1, 1.1, 20.6)])
def test_exact_window_matches_the_digest(M, low, high):
    w = loops.gain_window(loop(M), +1)
    assert len(w.intervals) == 1
    assert db(w.low) == pytest.approx(low, abs=0.05)
    assert db(w.high) == pytest.approx(high, abs=0.06)  # exact 35.35 dB at 30 kg


def test_thesis_window_read_off_the_plot_is_close():
    w = loops.gain_window(loop(30), +1)  # text: 15.7-35.5 dB
    assert abs(db(w.low) - 15.7) < 0.3 and abs(db(w.high) - 35.5) < 0.3


@pytest.mark.parametrize("M", [30, 1])
def test_window_edges_are_where_poles_cross(M):
    L = loop(M)
    w = loops.gain_window(L, +1)
    for edge, inside in ((w.low, 1.001), (w.high, 0.999)):
        assert loops.unstable_count(loops.closed_loop_poles(L, edge * inside, +1)) == 0
        assert loops.unstable_count(loops.closed_loop_poles(L, edge / inside, +1)) > 0
        poles = np.array(loops.closed_loop_poles(L, edge, +1))
        assert np.min(np.abs(poles.real)) < 1e-6 * np.max(np.abs(poles))  # a root on the axis


def test_robust_window_intersection():
    robust = loops.intersect_windows([loops.gain_window(loop(M), +1) for M in (1, 30)])
    assert db(robust.low) == pytest.approx(15.9, abs=0.05)
    assert db(robust.high) == pytest.approx(20.6, abs=0.05)
    assert robust.contains(10.0)  # K = 10 (20 dB), thesis 5.1.2
    # the thesis's "+14 dB" shortcut: 35.5 - 14 = 21.5 dB overestimates the exact 20.6 dB
    assert 20 * math.log10(math.sqrt(30)) == pytest.approx(14.77, abs=0.01)


def test_choose_sign_auto():
    ws = {
        s: loops.intersect_windows([loops.gain_window(loop(M), s) for M in (1, 30)])
        for s in (-1, 1)
    }
    sign, why = loops.choose_sign(ws)
    assert sign == 1 and "positive" in why
    assert loops.choose_sign(ws, "negative")[0] == -1


# -- Nyquist against closed-loop poles ---------------------------------------------------------------
@pytest.mark.parametrize("M", [30, 1])
@pytest.mark.parametrize("sign", [-1, 1])
def test_nyquist_count_equals_unstable_closed_loop_poles(M, sign):
    L = loop(M)
    w = loops.gain_window(L, sign)
    edges = [] if w.empty else [w.low, w.high]
    for K in np.logspace(-1, 2.5, 15):
        if any(abs(math.log(K / e)) < 0.02 for e in edges):
            continue
        c = loops.nyquist_count(L, K, sign)
        assert c.P == 1  # the plant pole at +70 rad/s
        assert c.Z == c.N + c.P
        assert loops.unstable_count(loops.closed_loop_poles(L, K, sign)) == c.Z, K
    assert (
        loops.nyquist_count(L, 10.0 if M == 30 else 5.0, +1).N == -1
    )  # one counter-clockwise turn of +1


# -- closed-loop poles two ways ----------------------------------------------------------------------
def test_inner_closed_loop_poles_at_30kg_match_the_thesis():
    C = PRINTED.transfer_function(10.0)
    T = loops.feedback_loop(C * G_IL * plant(30), H, +1)
    ref = control.feedback((C * G_IL * plant(30)).to_control(), H.to_control(), sign=1)
    assert np.sort_complex(T.poles()) == pytest.approx(
        np.sort_complex(control.poles(ref)), rel=1e-7
    )
    poles = np.sort_complex(np.array(T.poles()))
    real = sorted(p.real for p in poles if abs(p.imag) < 1e-9)
    assert real == pytest.approx([-304.3, -115.6], abs=0.1)
    pairs = [np.poly([p, p.conjugate()]).real for p in poles if p.imag > 1e-9]
    quad = sorted(pairs, key=lambda q: q[1])
    assert quad[0][1:] == pytest.approx([44.84, 2588], rel=2e-3)
    assert quad[1][1:] == pytest.approx([2352, 1.498e6], rel=1e-3)


def test_margins_against_control_and_window():
    L = loop(30)
    m = loops.loop_margins(L, 10.0, +1)
    gm, pm, _, _, wgc, _ = control.stability_margins((L * -10.0).to_control())
    assert m.phase_margin_deg == pytest.approx(pm)
    assert m.gain_crossover == pytest.approx(wgc)
    assert m.gain_crossover == pytest.approx(88, abs=3)  # "cruce por cero ... en 88 r/s"
    assert m.phase_margin_deg < 45  # thesis 5.1.3: "el margen de fase es menor que 45°"
    w = loops.gain_window(L, +1)
    assert m.downward_db == pytest.approx(db(10 / w.low))
    assert m.upward_db == pytest.approx(db(w.high / 10))


def test_crossover_gain():
    K = loops.crossover_gain(loop(30), 88.0)
    assert db(K) == pytest.approx(20.1, abs=0.05)  # the thesis rounds to 20 dB = 10


# -- outer loop ------------------------------------------------------------------------------------------
def inner_closed(M: float, net=PRINTED) -> TransferFunction:
    return loops.feedback_loop(net.transfer_function(10.0) * G_IL * plant(M), H, +1)


def test_outer_kint_limits():
    Lo = inner_closed(30) * H * lag_network(1.0, 0.1)
    pos, neg = loops.gain_window(Lo, +1), loops.gain_window(Lo, -1)
    assert pos.low == 0 and neg.low == 0
    assert pos.high == pytest.approx(698, rel=5e-3)  # digest ≈ 698 (text 669, read off fig. 5.19)
    assert neg.high == pytest.approx(0.736, rel=5e-3)  # digest 0.736 (text 0.74, fig. 5.17)
    exact = loops.gain_window(inner_closed(30, NET) * H * lag_network(1.0, 0.1), +1)
    assert exact.high == pytest.approx(698, rel=5e-3)


def test_outer_kint_50_steps_and_reference_gain():
    figs = {}
    for M in (30, 1):
        Lo = inner_closed(M) * H * lag_network(50.0, 0.1)
        kp = loops.dc_gain(Lo)
        if M == 30:
            assert kp == pytest.approx(-67.78, abs=0.01)  # eq. 5.15
            F = loops.reference_gain(kp, +1)
            assert pytest.approx(-1.015, abs=5e-4) == F  # eq. 5.18
        T = loops.feedback_loop(lag_network(50.0, 0.1) * inner_closed(M), H, +1) * F
        figs[M] = step_response_figures(T)
        info = control.step_info(T.to_control(), T=np.linspace(0, 3, 30001))
        assert figs[M].settling_time == pytest.approx(info["SettlingTime"], abs=2e-3)
    assert figs[30].settling_time == pytest.approx(0.6, abs=0.02)  # fig. 5.21
    assert figs[1].settling_time == pytest.approx(0.74, abs=0.01)  # fig. 5.22
    assert figs[30].overshoot == 0 and figs[1].overshoot == 0


def test_reference_gain_with_integrator():
    assert loops.reference_gain(math.inf, +1) == -1.0  # eq. 6.36
    assert loops.reference_gain(math.inf, -1) == 1.0


def test_feedback_loop_matches_control():
    F, Hh = plant(30) * G_IL, H
    for sign in (-1, 1):
        T = loops.feedback_loop(F, Hh, sign)
        ref = control.feedback(F.to_control(), Hh.to_control(), sign=sign)
        assert T(3j) == pytest.approx(complex(ref(3j)), rel=1e-9)


def test_step_figures_discrete_and_continuous_agree_with_control():
    T = TransferFunction((100.0,), (1.0, 2.0, 100.0))
    f = step_response_figures(T)
    zeta = 0.1
    assert f.overshoot == pytest.approx(
        math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-6
    )
    info = control.step_info(T.to_control(), T=np.linspace(0, 6, 60001))
    assert f.settling_time == pytest.approx(info["SettlingTime"], abs=1e-3)
    Tz = TransferFunction.from_control(control.sample_system(T.to_control(), 0.01, "zoh"))
    fz = step_response_figures(Tz)
    iz = control.step_info(Tz.to_control())
    assert fz.settling_time == pytest.approx(iz["SettlingTime"], abs=0.011)
    assert fz.overshoot == pytest.approx(iz["Overshoot"] / 100, abs=1e-6)
