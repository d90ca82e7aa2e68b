"""Sample-time rules (thesis ch. 2.1.6, Ec. 2.36-2.37; ch. 3.2.2-3.2.3 and annexes A, B)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from maglev_design.errors import DesignError
from maglev_design.lti import TransferFunction
from maglev_design.synthesis.sampling import SampleTime, sample_time_from_rule, truncate

# closed loops of the ESPE designs (thesis ch. 3.2.2 and 3.2.3)
PD_POLES = [-19.08, -5.99 + 206.67j, -5.99 - 206.67j]
PID_POLES = [-1.533 + 127.77j, -1.533 - 127.77j, -14.0 + 1.57j, -14.0 - 1.57j]


def test_espe_pd_rule():
    # thesis ch. 3.2.2 / annex A: ws > 25 wn, wn = 206.76 -> T < 1.21 ms -> T = 1 ms
    st_ = sample_time_from_rule(PD_POLES)
    assert isinstance(st_, SampleTime)
    assert st_.omega == pytest.approx(206.76, abs=0.01)
    assert st_.bound == pytest.approx(1.2155e-3, abs=5e-7)
    assert st_.T == 1e-3
    assert "25" in st_.rule and "truncated" in st_.rule
    # the text rounds wn to 207: 2π/(25·207) = 1.2141 ms, still 1 ms
    assert sample_time_from_rule(207.0).T == 1e-3


def test_espe_pid_rule():
    # thesis ch. 3.2.3 / annex B: the fastest closed-loop pole wn = 127.78 -> T < 1.96 ms -> 1 ms
    st_ = sample_time_from_rule(PID_POLES)
    assert st_.omega == pytest.approx(127.78, abs=0.01)
    assert st_.bound == pytest.approx(1.967e-3, abs=1e-6)  # the text truncates to 0.00196
    assert st_.T == 1e-3  # truncated, not rounded (rounding would give 2 ms)


def test_rule_takes_the_fastest_pole_of_a_transfer_function():
    den = np.real(np.poly(PD_POLES))
    st_ = sample_time_from_rule(TransferFunction((1.0,), den))
    assert st_.omega == pytest.approx(abs(PD_POLES[1]))


@pytest.mark.parametrize("factor", [20, 30])
def test_bandwidth_rule(factor):
    # Ec. 2.36 (ws/wb > 20) and Ec. 2.37 (30×) on the ESPE PD closed loop
    den = np.real(np.poly(PD_POLES))
    closed = TransferFunction((den[-1],), den)  # unit DC gain
    st_ = sample_time_from_rule(closed, rule="bandwidth", factor=factor)
    # independent route: the -3 dB point from the magnitude curve on a fine grid
    w = np.linspace(1.0, 1000.0, 200001)
    mag_db = 20 * np.log10(np.abs(np.polyval(closed.num, 1j * w) / np.polyval(den, 1j * w)))
    first_below = w[np.argmax(mag_db < -3.0)]
    assert st_.omega == pytest.approx(first_below, abs=0.01)
    assert st_.omega == pytest.approx(control.bandwidth(closed.to_control()))
    assert st_.bound == pytest.approx(2 * math.pi / (factor * st_.omega))
    assert truncate(st_.bound) == st_.T


def test_bandwidth_given_as_a_number():
    assert sample_time_from_rule(100.0, rule="bandwidth", factor=30).bound == pytest.approx(
        2 * math.pi / 3000
    )


def test_bad_requests():
    with pytest.raises(ValueError, match="rule"):
        sample_time_from_rule(100.0, rule="nyquist")
    with pytest.raises(DesignError, match="bandwidth"):
        sample_time_from_rule(TransferFunction((1.0, 0.0), (1.0, 1.0)), rule="bandwidth")
    with pytest.raises(DesignError):
        sample_time_from_rule([])
    with pytest.raises(DesignError):
        sample_time_from_rule(-5.0)


@pytest.mark.parametrize(
    "value, digits, expected",
    [
        (1.2155e-3, 1, 1e-3),
        (1.967e-3, 1, 1e-3),
        (2e-3, 1, 2e-3),
        (0.0098, 1, 0.009),
        (1.2155e-3, 2, 1.2e-3),
        (15.7, 1, 10.0),
    ],
)
def test_truncate(value, digits, expected):
    assert truncate(value, digits) == pytest.approx(expected, rel=1e-15)


@given(st.floats(min_value=1e-9, max_value=1e6), st.integers(min_value=1, max_value=4))
def test_truncate_properties(value, digits):
    t = truncate(value, digits)
    assert t <= value * (1 + 1e-12)
    # mantissa m in [10^(d-1), 10^d): floor(m)/m > 10^(d-1)/(10^(d-1) + 1)
    low = 10 ** (digits - 1)
    assert t > value * low / (low + 1) * (1 - 1e-12)
    mantissa = f"{t:.{digits + 3}e}".split("e")[0].replace(".", "").rstrip("0")
    assert len(mantissa.lstrip("-")) <= digits
