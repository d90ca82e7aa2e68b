"""Lead, lag and integrator networks (UNMdP 2022, ch. 5.1.2 eq. 5.6-5.7, ch. 5.2 eq. 5.12, ch. 6.5).

Thesis figures (digest, "Analog compensator (ch. 5)"): two lead sections of 65 deg at 200 rad/s,
alpha = 20.346, Wc = 44.3 rad/s, Wp = 902.1 rad/s; "at least 100 deg at 200 rad/s".
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from maglev_design.errors import DesignError
from maglev_design.synthesis.lead import (
    integrator,
    lag_network,
    lead_network,
    lead_sections,
    round_significant,
)


def test_unmdp_lead_network_figures():
    net = lead_network(math.radians(65), 200.0, 2)  # thesis eq. after 5.6
    assert net.alpha == pytest.approx(20.346, abs=5e-4)
    assert net.wc == pytest.approx(44.3, abs=0.05)
    assert net.wp == pytest.approx(902.1, abs=0.05)
    assert math.degrees(net.phase_at(200.0)) == pytest.approx(130.0, abs=1e-9)


def test_controller_form_eq_5_7():
    net = lead_network(math.radians(65), 200.0, 2)
    C = net.transfer_function(10.0)  # Gc = K [alpha (s + Wc)/(s + Wp)]^2, K = 10
    assert C.leading_gain == pytest.approx(10 * net.alpha**2)
    assert abs(C(0)) == pytest.approx(10.0)  # DC gain K
    assert abs(C(1e9j)) == pytest.approx(
        10 * net.alpha**2, rel=1e-5
    )  # high-frequency gain K alpha^n
    assert [round(z.real, 6) for z in C.zeros()] == [round(-net.wc, 6)] * 2
    assert [round(p.real, 6) for p in C.poles()] == [round(-net.wp, 6)] * 2


@settings(max_examples=40, deadline=None)
@given(phi=st.floats(5, 80), w0=st.floats(1.0, 1e4), n=st.integers(1, 3))
def test_maximum_lead_is_at_w0(phi, w0, n):
    net = lead_network(math.radians(phi), w0, n)
    w = w0 * np.logspace(-2, 2, 4001)
    phases = [net.phase_at(x) for x in w]
    assert w[int(np.argmax(phases))] == pytest.approx(w0, rel=5e-3)
    assert max(phases) == pytest.approx(n * math.radians(phi), rel=1e-6)
    # the phase of the transfer function agrees with phase_at
    C = net.transfer_function(1.0)
    assert np.angle(C(1j * w0)) == pytest.approx(
        math.remainder(n * math.radians(phi), 2 * math.pi), abs=1e-9
    )


def test_inverse_problem():
    n, phi = lead_sections(math.radians(100), math.radians(65))  # "at least 100 deg", max 65 deg
    assert (n, round(math.degrees(phi), 9)) == (2, 50.0)
    assert lead_sections(math.radians(130), math.radians(65))[0] == 2
    assert lead_sections(math.radians(131), math.radians(65))[0] == 3


def test_rounded_as_printed():
    net = lead_network(math.radians(65), 200.0, 2).rounded(3, 1)
    assert (net.alpha, net.wc, net.wp) == (20.346, 44.3, 902.1)
    assert net.frequency == pytest.approx(math.sqrt(44.3 * 902.1))


def test_lag_and_integrator():
    G = lag_network(50.0, 0.1)  # eq. 5.13: 50/(1 + s/0.1)
    assert G(0).real == pytest.approx(50.0)
    assert G.poles() == (pytest.approx(-0.1),)
    assert integrator(5.0).poles() == (0j,)  # eq. 6.35: 5/w


@pytest.mark.parametrize(
    "args", [(0.0, 200.0, 1), (math.pi / 2, 200.0, 1), (1.0, -1.0, 1), (1.0, 1.0, 0)]
)
def test_bad_lead_requests(args):
    with pytest.raises(DesignError):
        lead_network(*args)


def test_round_significant():
    assert round_significant(2630 * 20.3465**2, 3) == 1.09e6  # eq. 6.30 prints 1.09e6
    assert round_significant(0.0, 3) == 0.0
