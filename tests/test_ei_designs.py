"""End to end: the four UNMdP designs of specs/ei_levitator.yaml, JSON and human output.

Reference numbers (digest, UNMdP 2022 "Analog compensator (ch. 5)", "Digital (ch. 6)", "Known
slips"; issue 6 for the extra digits of Gc(z)):

analog_inner   alpha 20.346, Wc 44.3, Wp 902.1; K = 10; exact window 15.9-35.3 dB (30 kg),
               1.1-20.6 dB (1 kg); closed loop (30 kg) -304.3, -115.6, s² + 44.84 s + 2588,
               s² + 2352 s + 1.498e6
analog_outer   Kint = 50 (limit ≈ 698 positive / 0.736 negative at 30 kg), settling 0.6 s (30 kg)
               and 0.74 s (1 kg), no overshoot; kp = -67.78, F = -1.015; table 5.2 gaps
               2.0031, 3.0046, 4.0062, 5.0077 mm
digital_inner  T = 7/25 kHz; window 63.9-88.7 dB (30 kg), 49.2-73.9 dB (1 kg); K = 2630 (68.4 dB);
               Gc(z) = (8.6995e5 - 1.7184e6 z⁻¹ + 8.4863e5 z⁻²)/(1 - 1.55147 z⁻¹ + 0.60177 z⁻²)
digital_outer  Gext(w) = 5/w, Gext(z) = 0.0007 (1 + z⁻¹)/(1 - z⁻¹), F = -1; settling 0.626 s
               (30 kg), 0.752 s (1 kg), no overshoot (thesis 6.5.4)
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console

from maglev_design.cli.design import compute_document

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "specs" / "ei_levitator.yaml"


@pytest.fixture(scope="module")
def doc() -> dict:
    return compute_document(SPEC, (), ())


@pytest.fixture(scope="module")
def human(doc) -> str:
    from maglev_design.emit.human import render

    buf = io.StringIO()
    render(doc, console=Console(file=buf, width=200, highlight=False, markup=False, soft_wrap=True))
    return buf.getvalue()


def cases(design: dict) -> dict:
    return {c["name"]: c for c in design["cases"]}


def test_all_four_designs_present(doc):
    d = doc["designs"]
    assert [
        d[n]["kind"] for n in ("analog_inner", "analog_outer", "digital_inner", "digital_outer")
    ] == ["lead", "lag", "lead", "integrator"]
    assert [d[n]["plane"] for n in d] == ["s", "s", "w", "w"]
    assert all(
        d[n]["feedback"] == "positive" for n in d
    )  # both loops switched to positive (ch. 5.1.1, 5.2)
    assert "error" not in doc


def test_analog_inner(doc):
    d = doc["designs"]["analog_inner"]
    g = d["gains"]
    assert (g["alpha"], g["wc"], g["wp"], g["K"]) == (20.346, 44.3, 902.1, 10.0)
    assert g["window_low_dB"] == pytest.approx(15.9, abs=0.05)
    assert g["window_high_dB"] == pytest.approx(20.6, abs=0.05)
    per = d["gain_window"]["cases"]
    assert per["rated"]["intervals_db"][0] == pytest.approx([15.9, 35.35], abs=0.05)
    assert per["light"]["intervals_db"][0] == pytest.approx([1.1, 20.6], abs=0.05)
    poles = np.array([complex(*p) for p in d["closed_loop"]["poles"]])
    real = sorted(p.real for p in poles if abs(p.imag) < 1e-9)
    assert real == pytest.approx([-304.3, -115.6], abs=0.1)
    quads = sorted(
        (np.poly([p, p.conjugate()]).real for p in poles if p.imag > 0), key=lambda q: q[1]
    )
    assert quads[0][1:] == pytest.approx([44.84, 2588], rel=2e-3)
    assert quads[1][1:] == pytest.approx([2352, 1.498e6], rel=1e-3)
    c = cases(d)
    assert set(c) == {"light", "rated"}
    assert c["light"]["parameters"] == {"M": 1.0} and c["rated"]["parameters"] == {"M": 30.0}
    assert all(x["closed_loop"]["stable"] for x in c.values())
    assert all(x["nyquist"] == {"P": 1, "N": -1, "Z": 0, "critical_point": 1.0} for x in c.values())
    assert (
        c["rated"]["margins"]["phase_margin_deg"] < 45
        and c["light"]["margins"]["phase_margin_deg"] < 45
    )


def test_analog_outer(doc):
    d = doc["designs"]["analog_outer"]
    g = d["gains"]
    assert g["Kint"] == 50 and g["pole"] == 0.1
    assert g["kp"] == pytest.approx(-67.78, abs=0.01)
    assert g["F"] == pytest.approx(-1.015, abs=5e-4)
    lim = d["kint_windows_by_sign"]
    assert lim["positive"]["cases"]["rated"]["intervals"][0][1] == pytest.approx(698, rel=5e-3)
    assert lim["negative"]["cases"]["rated"]["intervals"][0][1] == pytest.approx(0.736, rel=5e-3)
    c = cases(d)
    assert c["rated"]["closed_loop"]["step"]["settling_time"] == pytest.approx(0.6, abs=0.02)
    assert c["light"]["closed_loop"]["step"]["settling_time"] == pytest.approx(0.74, abs=0.01)
    assert all(x["closed_loop"]["step"]["overshoot"] == 0 for x in c.values())
    reached = [p["gap_reached"] * 1e3 for p in d["reference_mapping"]["points"]]
    # table 5.2 divides by the rounded H(0) = 259.6; the spec's H(0) = tau kslope H0 = 259.57
    assert reached == pytest.approx([2.0031, 3.0046, 4.0062, 5.0077], abs=1e-3)
    used = [p["v_yref_used"] for p in d["reference_mapping"]["points"]]
    assert used == pytest.approx([3.92, 4.18, 4.44, 4.70])  # table 5.1


def test_digital_inner(doc):
    d = doc["designs"]["digital_inner"]
    g = d["gains"]
    assert g["K_designed"] == 2630 and g["controller_gain"] == pytest.approx(1.09e6)
    assert g["K_dB"] == pytest.approx(68.4, abs=0.02)
    assert g["window_low_dB"] == pytest.approx(63.9, abs=0.05)
    assert g["window_high_dB"] == pytest.approx(73.9, abs=0.05)
    assert d["gain_window"]["cases"]["rated"]["intervals_db"][0] == pytest.approx(
        [63.9, 88.7], abs=0.05
    )
    (z,) = d["discrete"]
    assert z["method"] == "tustin" and z["dt"] == pytest.approx(7 / 25e3)
    assert z["num"] == pytest.approx([8.6995e5, -1.7184e6, 8.4863e5], rel=1e-4)
    assert z["den"] == pytest.approx([1.0, -1.55147, 0.60177], abs=1e-5)
    assert d["closed_loop"]["transfer_function"]["dt"] == pytest.approx(7 / 25e3)
    assert all(math.hypot(*p) < 1 for p in d["closed_loop"]["poles"])


def test_digital_outer(doc):
    d = doc["designs"]["digital_outer"]
    assert d["gains"]["Kint"] == 5 and d["gains"]["F"] == -1.0
    (z,) = d["discrete"]
    assert z["num"] == pytest.approx([0.0007, 0.0007], rel=1e-9) and z["den"] == [1.0, -1.0]
    c = cases(d)
    assert c["rated"]["closed_loop"]["step"]["settling_time"] == pytest.approx(0.626, abs=0.005)
    assert c["light"]["closed_loop"]["step"]["settling_time"] == pytest.approx(0.752, abs=0.005)
    assert all(x["closed_loop"]["step"]["overshoot"] < 1e-6 for x in c.values())
    eqs = d["difference_equations"]
    assert eqs[1] == "Vref_c[n] = Vref_c[n-1] + 0.0007·Ve_ext[n] + 0.0007·Ve_ext[n-1]"  # eq. 6.41
    assert eqs[2] == "Ve_int[n] = Vref_c[n] + Y_g[n]"  # eq. 6.42
    assert eqs[3] == "Ve_ext[n] = -Y_ref[n] + Y_g[n]"  # eq. 6.43


def test_discrete_denominators_are_normalised(doc):
    for d in doc["designs"].values():
        for z in d["discrete"]:
            assert z["den"][0] == 1.0


def test_human_output_shows_the_figures(human):
    for text in (
        "Design analog_inner  kind lead, plane s, positive feedback",
        "15.89 to 20.58 dB",
        "auto picks positive feedback",
        "K = 10",
        "Kint = 50",
        "F = -1.01475",
        "kp = -67.781",
        "2.0033 mm",
        "C(w) = 5 / w",
        "0.0007·Ve_ext[n]",
        "869948·Ve_int[n]",
        "Ve_int[n] = Vref_c[n] + Y_g[n]",
    ):
        assert text in human, text


def test_other_mass_gives_a_consistent_design():
    d = compute_document(SPEC, ("M=15 kg",), ("analog_outer",))["designs"]["analog_outer"]
    assert "error" not in d
    assert d["gains"]["Kint"] == 50
    assert d["closed_loop"]["stable"] and all(c["closed_loop"]["stable"] for c in d["cases"])
    assert d["gains"]["F"] == pytest.approx((1 - d["gains"]["kp"]) / d["gains"]["kp"])


def test_smaller_gap_empties_the_window_for_K_10():
    doc = compute_document(SPEC, ("Y0=3 mm",), ("analog_inner", "analog_outer"))
    inner = doc["designs"]["analog_inner"]["error"]["reason"]
    assert "K = 10 (20 dB) lies outside the robust stable window" in inner
    assert doc["designs"]["analog_outer"]["error"]["reason"].startswith(
        "inner design 'analog_inner' cannot be met"
    )
    assert set(doc["error"]["designs"]) == {"analog_inner", "analog_outer"}
