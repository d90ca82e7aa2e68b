"""The w-plane route (UNMdP 2022, ch. 6.5-6.6).

Reference numbers (digest, "Digital (ch. 6)" and "Known slips"; issue 6 for the extra digits):

* controller rate 25 kHz/7 = 3571.4 Hz (the text says "3.5 kHz"; its coefficients only match 3571.4);
* G_T(z) = -3.2057e-10 (z + 3.729)(z + 0.2677)/((z - 0.9966)(z - 0.9806)(z - 1.02))  (eq. 6.21);
* G_T(w) = -8.0207e-11 (w - 1.238e4)(w - 7143)(w + 1.237e4)/((w - 70)(w + 70)(w + 12.17))  (6.22);
* window at 30 kg, text 64-88.6 dB, exact 63.9-88.7 dB; at 1 kg exact 49.2-73.9 dB (text 74.6);
* Gc(w) = 1.09e6 [(w + 44.3)/(w + 902.1)]² (6.30) ->
  Gc(z) = (8.6995e5 - 1.7184e6 z⁻¹ + 8.4863e5 z⁻²)/(1 - 1.55147 z⁻¹ + 0.60177 z⁻²)  (6.38);
* Gext(w) = 5/w -> Gext(z) = 0.0007 (1 + z⁻¹)/(1 - z⁻¹)  (6.39).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from maglev_design.lti import TransferFunction
from maglev_design.synthesis import loops
from maglev_design.synthesis.lead import lead_network
from maglev_design.synthesis.wplane import (
    controller_rate,
    error_equation,
    from_w,
    recurrence,
    to_w,
    w_of_z,
    z_of_w,
    zoh_forward,
)

T = 7 / 25e3
G_IL = TransferFunction((0.32 / 0.05333,), (0.01644 / 0.2, 1.0))


def forward(M: float) -> TransferFunction:
    return G_IL * TransferFunction((-1.2013 * math.sqrt(30 / M),), (1.0, 0.0, -4900.0))


def test_controller_rate():
    assert controller_rate(25e3, 7) == pytest.approx(3571.43, abs=0.01)
    assert 1 / controller_rate(25e3, 7) == pytest.approx(T)


def test_zoh_plant_eq_6_21():
    Gz = zoh_forward(forward(30), T)
    assert Gz.leading_gain == pytest.approx(-3.2057e-10, rel=1e-4)
    assert [z.real for z in Gz.zeros()] == pytest.approx([-3.729, -0.2677], abs=1e-3)
    assert [p.real for p in Gz.poles()] == pytest.approx([0.9806, 0.9966, 1.02], abs=5e-4)
    # 3.5 kHz (the rounded rate of the text) does not give the printed coefficients
    assert zoh_forward(forward(30), 1 / 3500).leading_gain != pytest.approx(-3.2057e-10, rel=1e-3)


def test_w_plant_eq_6_22():
    Gw = to_w(zoh_forward(forward(30), T))
    assert Gw.leading_gain == pytest.approx(-8.0207e-11, rel=1e-3)
    assert sorted(z.real for z in Gw.zeros()) == pytest.approx([-1.237e4, 7143, 1.238e4], rel=1e-3)
    assert sorted(p.real for p in Gw.poles()) == pytest.approx([-70, -12.17, 70], abs=0.01)


def test_bilinear_maps_are_inverse():
    Gz = zoh_forward(forward(1), T)
    back = from_w(to_w(Gz), T)
    for z in (0.3 + 0.2j, -0.5j, 2.0):
        assert back(z) == pytest.approx(Gz(z), rel=1e-7)
    for w in (-3 + 4j, 100j, -1e3):
        assert w_of_z(z_of_w(w, T), T) == pytest.approx(w)
    assert abs(z_of_w(1j * 500.0, T)) == pytest.approx(1.0)


@pytest.mark.parametrize(("M", "low", "high"), [(30, 63.9, 88.7), (1, 49.2, 73.9)])
def test_w_plane_window(M, low, high):
    L = lead_network(math.radians(65), 200.0, 2).transfer_function(1.0) * to_w(
        zoh_forward(forward(M), T)
    )
    assert loops.gain_window(L, -1).empty
    w = loops.gain_window(L, +1)
    assert 20 * math.log10(w.low) == pytest.approx(low, abs=0.05)
    assert 20 * math.log10(w.high) == pytest.approx(high, abs=0.05)
    assert w.contains(2630)  # K = 68.4 dB


def test_z_window_equals_w_window():
    """The same window from the z-domain loop (second route: roots inside the unit circle)."""
    net = lead_network(math.radians(65), 200.0, 2).transfer_function(1.0)
    Gz = zoh_forward(forward(30), T)
    Lz = from_w(net, T) * Gz
    w = loops.gain_window(net * to_w(Gz), +1)
    for K, stable in (
        (w.low * 0.99, False),
        (w.low * 1.01, True),
        (w.high * 0.99, True),
        (w.high * 1.01, False),
    ):
        poles = loops.closed_loop_poles(Lz, K, +1)
        assert (loops.unstable_count(poles, dt=T) == 0) is stable


def test_printed_controller_to_z_eq_6_38():
    Cw = TransferFunction.from_zpk([-44.3, -44.3], [-902.1, -902.1], 1.09e6)
    Cz = from_w(Cw, T)
    assert Cz.num == pytest.approx((8.6995e5, -1.7184e6, 8.4863e5), rel=1e-4)
    assert Cz.den == pytest.approx((1.0, -1.55147, 0.60177), abs=1e-5)
    eq = recurrence(Cz, "Ve_int", "V_ILref", 4)  # eq. 6.40
    assert eq.startswith(
        "V_ILref[n] = 1.551·V_ILref[n-1] - 0.6018·V_ILref[n-2] + 8.699e+05·Ve_int[n]"
    )


def test_integrator_to_z_eq_6_39():
    Gz = from_w(TransferFunction((5.0,), (1.0, 0.0)), T)
    assert Gz.num == pytest.approx((0.0007, 0.0007), rel=1e-12)
    assert Gz.den == (1.0, -1.0)
    assert (
        recurrence(Gz, "Ve_ext", "Vref_c", 3)
        == "Vref_c[n] = Vref_c[n-1] + 0.0007·Ve_ext[n] + 0.0007·Ve_ext[n-1]"
    )


def test_closed_loop_poles_map_between_planes():
    Cw = TransferFunction.from_zpk([-44.3, -44.3], [-902.1, -902.1], 1.09e6)
    Gz = zoh_forward(forward(30), T)
    pw = loops.closed_loop_poles(Cw * to_w(Gz), 1.0, +1)
    pz = loops.closed_loop_poles(from_w(Cw, T) * Gz, 1.0, +1)
    mapped = np.sort_complex(np.array([z_of_w(p, T) for p in pw]))
    assert mapped == pytest.approx(np.sort_complex(np.array(pz)), abs=1e-7)
    # thesis 6.5.3.4: (w + 1197)(w + 471.1)(w + 103.6)(w² + 44.34 w + 2383)
    real = sorted(p.real for p in pw if abs(p.imag) < 1e-9)
    assert real == pytest.approx([-1197, -471.1, -103.6], rel=3e-3)


def test_error_equations_6_42_6_43():
    assert (
        error_equation("Ve_int", ((1.0, "Vref_c"),), "Y_g", +1) == "Ve_int[n] = Vref_c[n] + Y_g[n]"
    )
    assert (
        error_equation("Ve_ext", ((-1.0, "Y_ref"),), "Y_g", +1) == "Ve_ext[n] = -Y_ref[n] + Y_g[n]"
    )
