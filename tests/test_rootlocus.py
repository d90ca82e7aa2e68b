"""Root-locus designs on the ESPE plant (thesis ch. 3.1-3.3, annexes A-C; DIGEST ESPE section)."""

from __future__ import annotations

import cmath
import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from maglev_design.discretize import discretize
from maglev_design.errors import DesignError
from maglev_design.lti import StateSpace, TransferFunction
from maglev_design.synthesis.rootlocus import (
    asymptotes,
    design_p,
    design_pd,
    design_pi,
    design_pid,
    design_pid_z,
    feedback_sign_for,
    real_axis_segments,
    stable_gain_ranges,
)
from maglev_design.synthesis.targets import design_target, to_z

try:
    import espe_plant as espe
except ModuleNotFoundError:  # tests/ turned into a package
    from tests import espe_plant as espe


@pytest.fixture
def no_step(monkeypatch):
    """Skip the step simulation (0.2 s a design) in tests that do not look at it."""
    monkeypatch.setattr("maglev_design.synthesis.rootlocus.step_figures", lambda sys: None)


@pytest.fixture(scope="module")
def G():
    return espe.espe_plant()


@pytest.fixture(scope="module")
def pd_target():
    return design_target(overshoot=0.8, settling_time=0.7)  # thesis ch. 3.2.2


@pytest.fixture(scope="module")
def pid_target():
    return design_target(overshoot=0.963, settling_time=3.0)  # thesis ch. 3.2.3


# -- independent checks -------------------------------------------------------------------------
def physical_closed_loop_poles(result, plant):
    """Closed-loop poles of the loop around the *physical* plant, with python-control."""
    loop = result.controller.to_control() * plant.to_control()
    return np.sort_complex(control.poles(control.feedback(loop, 1, sign=result.feedback_sign)))


def assert_same_roots(a, b, tol):
    """Same multiset of roots to ``tol`` (absolute)."""
    a, b = np.sort_complex(np.asarray(a, complex)), np.sort_complex(np.asarray(b, complex))
    assert len(a) == len(b)
    for x in a:
        assert np.min(np.abs(b - x)) < tol, (x, b)


def assert_on_locus(result, plant, point):
    """Angle criterion: K C(x) Gd(x) = -1 at the target (Gd = -G with positive feedback)."""
    design_plant = -plant if result.feedback_sign > 0 else plant
    value = result.controller(point) * design_plant(point)
    assert abs(value) == pytest.approx(1.0, rel=1e-9)  # magnitude criterion
    assert abs(abs(math.degrees(cmath.phase(value))) - 180.0) < 1e-7  # angle criterion


def rows(table):
    return {r[0]: r for r in table.rows}


# -- the plant ----------------------------------------------------------------------------------
def test_plant_from_hand_formulas(G):
    # DIGEST ESPE "Linearisation" (checked): x3 0.2840, u 0.1540, a21 1458.6, a23 -68.8819,
    # a33 -31.0685, b3 76.0068, G = -5235/(s³ + 31.07 s² - 1459 s - 45320), poles ±38.19, -31.07
    figures = [
        (espe.X3, 0.2840, 5e-5),
        (espe.U0, 0.1540, 5e-5),
        (espe.A21, 1458.6, 0.05),
        (espe.A23, -68.8819, 5e-5),
        (espe.A33, -31.0685, 5e-5),
        (espe.B3, 76.0068, 5e-5),
    ]
    for value, printed, half_unit in figures:
        assert value == pytest.approx(printed, abs=half_unit)
    assert G.num[0] == pytest.approx(-5235, abs=1)
    # printed to 4 significant digits: half a unit in the last printed place
    for coeff, printed, half_unit in zip(
        G.den, (1.0, 31.07, -1459, -45320), (0, 5e-3, 0.5, 5), strict=True
    ):
        assert coeff == pytest.approx(printed, abs=half_unit)
    assert_same_roots(G.poles(), [-38.19, -31.07, 38.19], 5e-3)
    # second route: the state-space matrices through python-control's ss2tf
    ss_tf = StateSpace(espe.A, espe.B, espe.C, [[0.0]]).transfer_function()
    assert ss_tf.num[-1] == pytest.approx(G.num[0], rel=1e-9)
    assert ss_tf.den == pytest.approx(G.den, rel=1e-9)


def test_feedback_sign(G):
    assert feedback_sign_for(G) == 1  # negative root-locus gain (ch. 3.1)
    assert feedback_sign_for(-G) == -1
    assert G(0).real > 0  # the DC gain is positive: the sign comes from num[0]/den[0]


# -- P and PI: impossible on this plant ----------------------------------------------------------
def test_p_is_impossible_and_says_why(G):
    with pytest.raises(DesignError) as info:
        design_p(G)
    err = info.value
    assert err.details["fixed_coefficient"]["power"] == 1
    assert err.details["fixed_coefficient"]["value"] == pytest.approx(-1458.61, abs=0.01)
    assert err.details["centroid"] == pytest.approx(-31.0685 / 3, abs=1e-3)
    assert err.details["asymptote_angles"] == (60.0, 180.0, 300.0)
    assert "38.1918" in err.reason and "60°" in err.reason and "s^1" in err.reason
    assert [n for _, _, n in err.details["sweep"]] == [1, 2]  # (0, 8.656): 1 RHP pole; beyond: 2
    assert "0 < K < 8.656: 1 closed-loop pole(s) in the RHP (real)" in err.reason
    # independent gain sweep with python-control, positive feedback on G (thesis ch. 3.1)
    for k in np.geomspace(1e-3, 1e5, 60):
        poles = control.poles(control.feedback(k * G.to_control(), 1, sign=1))
        assert np.max(poles.real) > 0


def test_p_crossing_gain_is_where_the_rhp_branch_reaches_the_origin(G):
    ranges, sweep = stable_gain_ranges(-G)
    assert ranges == ()
    k0 = -G.den[-1] / -G.num[0]  # 45320/5235 = 8.657 with the printed coefficients
    assert k0 == pytest.approx(45320 / 5235, abs=2e-3)
    assert sweep[0][:2] == pytest.approx((0.0, k0)) and sweep[1][1] == math.inf
    assert sweep[0][3] == 1 and sweep[1][3] == 2


@pytest.mark.parametrize("zero", [60.0, 20.0, -10.0, -35.0, -50.0])  # the intervals of table 3.1
def test_pi_is_impossible_for_every_zero_interval(G, zero):
    with pytest.raises(DesignError) as info:
        design_pi(G, zero=zero)
    assert info.value.details["fixed_coefficient"]["power"] == 2
    for k in np.geomspace(1e-3, 1e5, 40):
        c = control.tf([k, -k * zero], [1, 0])
        poles = control.poles(control.feedback(c * G.to_control(), 1, sign=1))
        assert np.max(poles.real) > -1e-9


def test_pi_free_zero_is_impossible(G, pid_target):
    for target in (None, pid_target):
        with pytest.raises(DesignError, match="any zero position") as info:
            design_pi(G, target)
        assert "(-31.0685 - a)/3" in info.value.reason


# -- P and PI on plants they can stabilise --------------------------------------------------------
def test_p_centre_of_a_bounded_range(no_step):
    plant = TransferFunction((1.0,), (1.0, 6.0, 11.0, 6.0))  # Routh: stable for K < 60
    r = design_p(plant)
    assert r.gains["K"] == pytest.approx(30.0)
    assert r.closed_loop.stable and r.feedback_sign == -1
    assert "0 < K < 60" in r.notes[-1]
    assert_same_roots(r.closed_loop.poles, physical_closed_loop_poles(r, plant), 1e-9)


def test_p_on_an_unstable_plant(no_step):
    plant = TransferFunction((1.0,), (1.0, 4.0, -5.0))  # (s - 1)(s + 5): stable for K > 5
    r = design_p(plant)
    assert r.gains["K"] == pytest.approx(10.0)
    assert r.closed_loop.stable


def test_p_target_on_the_locus(no_step):
    plant = TransferFunction((1.0,), (1.0, 2.0, 0.0))  # locus Re s = -1
    target = design_target(zeta=0.5, wn=2.0)  # -1 ± j1.732
    r = design_p(plant, target)
    assert r.gains["K"] == pytest.approx(4.0)
    assert_on_locus(r, plant, target.poles[0])
    assert not r.warnings


def test_p_target_off_the_locus_warns(no_step):
    plant = TransferFunction((1.0,), (1.0, 2.0, 0.0))
    r = design_p(plant, design_target(zeta=0.5, wn=5.0))
    assert r.warnings and "not on this root locus" in r.warnings[0]


def test_pi_on_a_stable_plant(no_step):
    plant = TransferFunction((1.0,), (1.0, 3.0, 2.0))
    r = design_pi(plant, zero=-0.5)
    assert r.closed_loop.stable and r.gains["ki"] == pytest.approx(0.5 * r.gains["K"])
    r = design_pi(plant)
    assert r.closed_loop.stable and r.gains["zeros"][0].real < 0
    target = design_target(zeta=0.5, wn=1.0)
    r = design_pi(plant, target)
    assert r.gains["zeros"][0] == pytest.approx(-2.0)  # the zero cancels the pole at -2
    assert_on_locus(r, plant, target.poles[0])


def test_locus_geometry_helpers(G):
    centroid, angles = asymptotes(-G)
    assert centroid == pytest.approx(-10.3562, abs=1e-4) and angles == (60.0, 180.0, 300.0)
    segments = real_axis_segments(-G)
    assert segments[0][0] == -math.inf
    assert segments[1] == pytest.approx((-31.0685, 38.1918), abs=1e-4)


# -- PD (thesis ch. 3.2.2, annex A; DIGEST ESPE PD, checked) -------------------------------------
def test_pd_espe(G, pd_target, no_step):
    r = design_pd(G, pd_target)
    table = rows(r.tables[0])
    assert float(table["sum of angles"][2]) == pytest.approx(-262.1195, abs=1e-3)
    assert float(table["angle to compensate"][2]) == pytest.approx(82.1195, abs=1e-3)
    angles = sorted(float(row[2]) for row in r.tables[0].rows if row[0] == "plant pole")
    assert angles == pytest.approx([-115.81, -75.1694, -71.13], abs=1e-2)  # thesis truncates
    assert r.gains["zeros"][0].real == pytest.approx(-19.377, abs=5e-4)
    assert r.gains["K"] == pytest.approx(1.9668, abs=5e-5)
    assert r.gains["kd"] == r.gains["K"]
    assert r.gains["kp"] == pytest.approx(38.1102, abs=5e-3)
    assert r.kind == "pd" and r.plane == "s" and r.feedback_sign == 1
    assert any("positive feedback" in n for n in r.notes)
    assert_on_locus(r, G, pd_target.poles[0])
    assert_same_roots(r.closed_loop.poles, physical_closed_loop_poles(r, G), 1e-8)
    assert min(abs(p - pd_target.poles[0]) for p in r.closed_loop.poles) < 1e-6
    # Kpp = K C0(0) Gd(0) = -4.4029, e = 1/(1 + Kpp) -> |e| = 29.4 %
    kpp = r.controller(0) * (-G)(0)
    assert kpp.real == pytest.approx(-4.4029, abs=5e-4)
    assert abs(1 / (1 + kpp)) == pytest.approx(0.294, abs=5e-4)


def test_pd_espe_steady_state_error(G, pd_target):
    r = design_pd(G, pd_target, steady_state_error=0.05)
    # DIGEST: |Kpp| = 19, K = 8.4872 (text 8.48), kp = 164.46 (text 164.34), kd = K
    assert r.gains["Kpp"] == pytest.approx(-19.0)
    assert r.gains["gain_factor"] == pytest.approx(19 / 4.4029, abs=1e-3)  # text rounds to 4.31
    assert r.gains["K"] == pytest.approx(8.4872, abs=5e-5)
    assert r.gains["kp"] == pytest.approx(164.46, abs=5e-3)
    assert r.gains["kd"] == r.gains["K"]
    assert r.gains["K_root_locus"] == pytest.approx(1.9668, abs=5e-5)
    # the error actually reached with Kpp = -19 is 1/(1 - 19) = -5.56 %
    assert r.gains["steady_state_error"] == pytest.approx(-1 / 18)
    # closed loop: -5.99 ± j206.67, -19.08 (thesis ch. 3.2.2)
    assert_same_roots(r.closed_loop.poles, [-5.99 + 206.67j, -5.99 - 206.67j, -19.08], 5e-3)
    assert_same_roots(r.closed_loop.poles, physical_closed_loop_poles(r, G), 1e-8)
    assert r.closed_loop.stable
    # thesis: "the maximum peak reaches 88 %"; final value 1/(1 - 1/19) ... = 19/18
    assert r.closed_loop.step.overshoot == pytest.approx(0.88, abs=0.01)
    assert r.closed_loop.step.steady_state == pytest.approx(19 / 18, rel=1e-6)
    assert len(r.tables) == 2


# -- PID (thesis ch. 3.2.3, annex B; DIGEST ESPE PID, checked) -----------------------------------
def test_pid_espe(G, pid_target):
    r = design_pid(G, pid_target)
    table = rows(r.tables[0])
    assert float(table["sum of angles"][2]) == pytest.approx(-348.934, abs=1e-3)
    assert float(table["angle to compensate"][2]) == pytest.approx(168.934, abs=1e-3)
    assert float(table["controller pole"][2]) == pytest.approx(-90.6876, abs=1e-3)
    angles = sorted(float(row[2]) for row in r.tables[0].rows if row[0] == "plant pole")
    assert angles == pytest.approx([-107.2713, -76.9840, -73.9911], abs=1e-3)
    z1, z2 = (z.real for z in r.gains["zeros"])
    assert z1 == pytest.approx(-17.725, abs=5e-4)  # 49 % of the angle
    assert z2 == pytest.approx(-10.117, abs=1e-3)  # 51 %
    assert r.gains["K"] == pytest.approx(3.4515, abs=5e-5)
    assert r.gains["kp"] == pytest.approx(96.097, abs=5e-3)
    assert r.gains["ki"] == pytest.approx(618.956, abs=5e-3)
    assert r.gains["kd"] == pytest.approx(3.4515, abs=5e-5)
    assert r.controller.den == (1.0, 0.0)
    assert r.controller.num == pytest.approx((r.gains["kd"], r.gains["kp"], r.gains["ki"]))
    assert_on_locus(r, G, pid_target.poles[0])
    expected = [-1.533 + 127.77j, -1.533 - 127.77j, -14.0 + 1.57j, -14.0 - 1.57j]
    assert_same_roots(r.closed_loop.poles, expected, 5e-3)
    assert_same_roots(r.closed_loop.poles, physical_closed_loop_poles(r, G), 1e-8)
    assert r.closed_loop.step.steady_state == pytest.approx(1.0)  # integral action
    assert r.closed_loop.step.overshoot == pytest.approx(1.17, abs=0.02)  # thesis: 90 % -> 117 %


@pytest.mark.parametrize("split", [0.47, 0.5, 0.53])
def test_pid_split_keeps_the_target(G, pid_target, split, no_step):
    r = design_pid(G, pid_target, split=split)
    assert_on_locus(r, G, pid_target.poles[0])
    assert all(z.real < 0 for z in r.gains["zeros"])


@pytest.mark.parametrize("split", [0.2, 0.4, 0.6])
def test_pid_split_far_from_half_puts_a_zero_in_the_rhp(G, pid_target, split):
    # each zero can give at most 90.69° (the test point is only 1.533 left of the axis)
    with pytest.raises(DesignError, match="right half plane"):
        design_pid(G, pid_target, split=split)


def test_pid_one_zero_given(G, pid_target, no_step):
    r = design_pid(G, pid_target, zero=-17.72487787)
    assert r.gains["zeros"][1].real == pytest.approx(-10.1175, abs=1e-4)
    r = design_pid(G, pid_target, zero=-5.0)
    assert_on_locus(r, G, pid_target.poles[0])


# -- PID in the z-plane (thesis ch. 3.3.1, annex C; DIGEST ESPE PID z, checked) -------------------
def test_pid_z_espe(G, pid_target):
    Gz = discretize(G, 1e-3, "zoh")
    # 8.6591e-7 (z + 3.704)(z + 0.2658)/((z - 0.9694)(z - 0.9625)(z - 1.039)), times -1
    assert Gz.leading_gain == pytest.approx(-8.6591e-7, rel=1e-4)
    assert_same_roots(Gz.zeros(), [-3.704, -0.2658], 5e-4)
    assert_same_roots(Gz.poles(), [0.9694, 0.9625, 1.039], 5e-4)
    tz = to_z(pid_target, 1e-3)
    r = design_pid_z(Gz, tz)
    z1, z2 = (z.real for z in r.gains["zeros"])
    assert z1 == pytest.approx(0.9902, abs=5e-5)
    assert z2 == pytest.approx(0.9984, abs=5e-5)
    assert r.gains["K"] == pytest.approx(3498.9, rel=2e-5)
    assert r.plane == "z" and r.controller.dt == 1e-3
    assert r.controller.den == (1.0, -1.0, 0.0)  # poles z = 0, 1
    table = rows(r.tables[0])
    assert float(table["controller pole"][2]) == pytest.approx(-94.3469, abs=1e-3)
    assert_on_locus(r, Gz, tz.poles[0])
    assert_same_roots(r.closed_loop.poles, physical_closed_loop_poles(r, Gz), 1e-7)
    assert min(abs(p - tz.poles[0]) for p in r.closed_loop.poles) < 1e-7
    assert r.closed_loop.stable and r.closed_loop.step.steady_state == pytest.approx(1.0)
    # the s-plane target is mapped with the plant's sample time
    assert design_pid_z(Gz, pid_target).gains["K"] == pytest.approx(r.gains["K"])


# -- impossible requests --------------------------------------------------------------------------
def test_angle_too_large_for_one_zero():
    plant = TransferFunction((1.0,), (1.0, 1.0))
    with pytest.raises(DesignError, match="between 0° and 180°"):
        design_pd(plant, design_target(poles=[-1 + 1j]))  # needs 270°


def test_zero_in_the_rhp():
    plant = TransferFunction((1.0,), (1.0, 0.0, 0.0, 0.0))  # 1/s³ at -0.1 + j: zero at +0.206
    with pytest.raises(DesignError, match="right half plane"):
        design_pd(plant, design_target(poles=[-0.1 + 1j]))


def test_bad_arguments(G, pid_target):
    with pytest.raises(DesignError, match="split"):
        design_pid(G, pid_target, split=1.2)
    with pytest.raises(DesignError, match="s-plane target"):
        design_pd(G, to_z(pid_target, 1e-3))
    with pytest.raises(DesignError, match="discrete"):
        design_pid_z(G, pid_target)
    with pytest.raises(DesignError, match="needs a target"):
        design_pd(G, None)


# -- property: any PD the tool returns has the target among its closed-loop poles ---------------
@settings(max_examples=30, deadline=None)
@given(st.floats(min_value=0.02, max_value=0.6), st.floats(min_value=20.0, max_value=400.0))
def test_pd_property(zeta, wn):
    plant = espe.espe_plant()
    target = design_target(zeta=zeta, wn=wn)
    with pytest.MonkeyPatch.context() as patch:  # no step simulation: poles only
        patch.setattr("maglev_design.synthesis.rootlocus.step_figures", lambda sys: None)
        try:
            r = design_pd(plant, target)
        except DesignError:
            return
    assert_on_locus(r, plant, target.poles[0])
    assert_same_roots(r.closed_loop.poles, physical_closed_loop_poles(r, plant), 1e-7)
