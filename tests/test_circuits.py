"""Analog stage library: E-series, symbolic transfer functions against hand-derived ones, the
design equations, the thesis' numbers (UNMdP 2022, ch. 3-6) and the sizing rules.

Every topology's transfer function comes out of its node equations (``circuits.symbolic``); the
hand-derived forms below are typed in from the circuit analysis (the thesis' equations, with the
loading terms it neglects).  Nothing here reads outside the repository.
"""

from __future__ import annotations

import math

import pytest
import sympy as sp

from maglev_design.circuits import series as es
from maglev_design.circuits.sizing import RULES, run_rule
from maglev_design.circuits.stages import TOPOLOGIES, TOPOLOGY_NAMES
from maglev_design.circuits.stages.base import realize

s = sp.Symbol("s")


def P(*names):
    return [sp.Symbol(n, positive=True) for n in names]


# -- E-series -------------------------------------------------------------------------------------
def test_series_sizes_and_nesting():
    for name, n in (
        ("E3", 3),
        ("E6", 6),
        ("E12", 12),
        ("E24", 24),
        ("E48", 48),
        ("E96", 96),
        ("E192", 192),
    ):
        assert len(es.mantissas(name)) == n
        assert list(es.mantissas(name)) == sorted(es.mantissas(name))
    for small, big in (
        ("E3", "E6"),
        ("E6", "E12"),
        ("E12", "E24"),
        ("E48", "E96"),
        ("E96", "E192"),
    ):
        assert set(es.mantissas(small)) <= set(es.mantissas(big))


def test_series_known_values():
    e96 = es.mantissas("E96")
    assert {1.0, 1.1, 2.15, 4.53, 9.09, 9.76} <= set(e96)
    assert 9.2 in es.mantissas("E192") and 9.19 not in es.mantissas("E192")  # IEC 60063 exception
    assert es.mantissas("E24")[10:13] == (2.7, 3.0, 3.3)


def test_rounding_is_by_log_distance():
    # E24 neighbours of 1.05 are 1.0 and 1.1: a linear tie, but 1.1/1.05 < 1.05/1.0 in ratio
    assert es.nearest(1.05, "E24") == 1.1
    assert es.nearest(1.048, "E24") == 1.0
    assert es.nearest(454.5e3, "E96") == 453e3
    assert es.nearest(5.24e-6, "E12") == 5.6e-6
    assert es.neighbours(21464.8, "E96") == (21000.0, 21500.0)
    assert es.steps(9.09e3, "E96", 1) == 9.31e3 and es.steps(1e3, "E96", -1) == 976.0


def test_thesis_values_and_series():
    assert es.smallest_series(459e3) == "E192" and not es.is_standard(459e3, "E96")
    assert es.smallest_series(9.2e3) == "E192"
    assert es.smallest_series(50e3) is None and es.smallest_series(1072) is None
    assert es.smallest_series(21.5e3) == "E48"


# -- symbolic transfer functions against the hand-derived ones ------------------------------------
def _same(expr, hand):
    assert sp.simplify(sp.cancel(expr - hand)) == 0, (sp.factor(expr), hand)


def test_inverting_lead_tf():
    Cx, Rx, R1, Ra, Rb = P("Cx", "Rx", "R1", "Ra", "Rb")
    # out = -(Ra/Rb)(1 + R1/Ra + R1/Z), Z = Rx + 1/(s Cx)   (T network in the feedback)
    hand = -(Ra / Rb) * (1 + R1 / Ra + R1 / (Rx + 1 / (s * Cx)))
    _same(TOPOLOGIES["inverting_lead"].symbolic_tf(), hand)
    # the thesis' form (eq. 5.50) is the limit Ra -> oo with Ra = Rb
    lim = sp.limit(TOPOLOGIES["inverting_lead"].symbolic_tf().subs(Rb, Ra), Ra, sp.oo)
    _same(lim, -(1 + s * Cx * (R1 + Rx)) / (1 + s * Cx * Rx))


@pytest.mark.parametrize(
    "name,refs",
    [
        ("lossy_integrator", ("R305", "R300", "C300", "R307", "R311")),
        ("rl_compensation", ("R3", "R4", "C1", "R2", "R1")),
    ],
)
def test_biased_lowpass_tf_and_bias(name, refs):
    rin, rf, cf, rtop, rbot = P(*refs)
    topo = TOPOLOGIES[name]
    _same(topo.symbolic_tf(), -(rf / rin) / (1 + s * rf * cf))
    vin, vb = P("Vin", "Vb")
    vplus = vb * rbot / (rtop + rbot)  # eq. 5.28 / 4.41 at DC
    _same(topo.symbolic_dc(), vplus * (1 + rf / rin) - vin * rf / rin)


def test_summing_difference_tf():
    R1, R3, R5, R4, R2 = P("R1", "R3", "R5", "R4", "R2")
    vop, vest, vy = P("Vop", "Vestim", "Vyref")
    par = lambda a, b: a * b / (a + b)  # noqa: E731
    hand = (vop * par(R3, R5) / (R1 + par(R3, R5)) + vest * par(R1, R5) / (R3 + par(R1, R5))) * (
        1 + R2 / R4
    ) - vy * R2 / R4  # the thesis' expression under eq. 5.22
    _same(TOPOLOGIES["summing_difference"].symbolic_nodes()["out"], hand)


def test_input_subtractor_tf():
    R1, R2, R3, R4, R5 = P("R1", "R2", "R3", "R4", "R5")
    vr, vop, vf = P("ViLref", "Vop", "ViLfeed")
    par = lambda a, b: a * b / (a + b)  # noqa: E731
    hand = (
        par(R2, R3) / (R1 + par(R2, R3)) * (R4 + R5) / R5 * vr
        - R4 / R5 * vf
        + par(R1, R3) / (R2 + par(R1, R3)) * (R4 + R5) / R5 * vop
    )  # eq. under 3.35
    _same(TOPOLOGIES["input_subtractor"].symbolic_nodes()["out"], hand)


def test_inner_summer_and_gain_offset_tf():
    R302, R304, R306, R308 = P("R302", "R304", "R306", "R308")
    vop, vest, vr = P("Vop", "Vestim", "Vrefc")
    hand = (vop * R304 + vest * R302) / (R302 + R304) * (1 + R308 / R306) - vr * R308 / R306
    _same(TOPOLOGIES["inner_summer"].symbolic_nodes()["out"], hand)
    R319, R321, R322, R323 = P("R319", "R321", "R322", "R323")
    vop, vaf, vop2 = P("Vop", "Vaf", "Vop2")
    hand = (vop * R321 / (R321 + R319) + vaf * R319 / (R321 + R319)) * (
        1 + R323 / R322
    ) - vop2 * R323 / R322
    _same(TOPOLOGIES["gain_offset"].symbolic_nodes()["out"], hand)  # eq. 5.53


def test_differentiator_tf_and_beta():
    C1, R1, R2 = P("C1", "R1", "R2")
    topo = TOPOLOGIES["differentiator"]
    _same(topo.symbolic_tf(), -s * R1 * C1 / (1 + s * R2 * C1))
    from maglev_design.circuits.symbolic import transfer

    beta = transfer(topo.beta_elements, "n", "Vt")
    _same(1 / beta, (1 + s * C1 * (R1 + R2)) / (1 + s * C1 * R2))  # eq. 4.19


def test_differentiator_closed_loop_with_finite_gain():
    C1, R1, R2 = P("C1", "R1", "R2")
    A = sp.Symbol("A")
    tf = sp.cancel(
        sp.diff(TOPOLOGIES["differentiator"].symbolic_nodes("finite")["out"], P("Vin")[0])
    )
    beta = (1 + s * C1 * R2) / (1 + s * C1 * (R1 + R2))
    gin = s * C1 * R1 / (1 + s * C1 * (R1 + R2))
    _same(tf, -gin * A / (1 + A * beta))  # eq. 4.20 with the compensation resistor


def test_hysteresis_node_equation():
    R7, R8 = P("R7", "R8")
    vh, vref = P("Vh", "Vref")
    _same(
        TOPOLOGIES["hysteresis_comparator"].symbolic_nodes()["p"],
        vh * R8 / (R8 + R7) + vref * R7 / (R8 + R7),
    )  # eq. 3.46


def test_sallen_key_tf():
    R1, R2, C1, C2 = P("R1", "R2", "C1", "C2")
    _same(
        TOPOLOGIES["sallen_key_lowpass"].symbolic_tf(),
        1 / (s**2 * R1 * R2 * C1 * C2 + s * C2 * (R1 + R2) + 1),
    )


def test_bandpass_tf_matched():
    R405, C404, R404, C402 = P("R405", "C404", "R404", "C402")
    topo = TOPOLOGIES["bandpass_gain"]
    matched = {
        sp.Symbol(k, positive=True): sp.Symbol(v, positive=True) for k, v in topo.tied.items()
    }
    tf = topo.symbolic_tf().subs(matched)
    _same(tf, s * C404 * R404 / ((1 + s * C402 * R404) * (1 + s * C404 * R405)))  # ch. 6.4.1.2


def test_rc_and_shelf_lowpass_tf():
    R401, C401 = P("R401", "C401")
    _same(TOPOLOGIES["rc_lowpass"].symbolic_tf(), 1 / (1 + s * R401 * C401))
    R400, R402, C400 = P("R400", "R402", "C400")
    _same(
        TOPOLOGIES["shelf_lowpass"].symbolic_tf(), R402 / R400 / (1 + s * C400 * R402) + 1
    )  # ch. 6.4.2.1


def test_reference_divider_nodes():
    R1, R2, R3 = P("R1", "R2", "R3")
    vs = P("Vs")[0]
    n = TOPOLOGIES["reference_divider"].symbolic_nodes()
    _same(n["top"], vs * (R2 + R3) / (R1 + R2 + R3))
    _same(n["bot"], vs * R3 / (R1 + R2 + R3))


def test_every_topology_is_registered_and_tested():
    assert set(TOPOLOGY_NAMES) == set(TOPOLOGIES.keys())


# -- the thesis' numbers -------------------------------------------------------------------------
def _ideal(st):
    return {c.ref: c.ideal for c in st.components}


def _chosen(st):
    return {c.ref: c.value for c in st.components}


def test_lead_section_thesis_method():
    st = realize(
        TOPOLOGIES["inverting_lead"],
        "lead",
        {"zero": 44.3, "pole": 902.1, "gain": 1.0},
        fixed={"Cx": 1e-6, "Ra": 200e3},
        options={"method": "thesis"},
    )
    ideal = _ideal(st)
    assert ideal["Rx"] == pytest.approx(1108.5, abs=0.1)  # thesis 1.1 kΩ
    assert ideal["R1"] == pytest.approx(21465, abs=1)  # thesis 21.5 kΩ
    assert ideal["Rb"] == ideal["Ra"] == 200e3
    assert _chosen(st)["Rx"] == 1100 and _chosen(st)["R1"] == 21500
    # the exact circuit with these values: the approximation Ra >> R1 costs ~10 % (warning)
    assert st.error["figures"]["zero"] > 0.09 and st.warnings
    assert any("exact equations" in n for n in st.notes)


def test_lead_section_exact_method_meets_targets():
    st = realize(TOPOLOGIES["inverting_lead"], "lead", {"zero": 44.3, "pole": 902.1, "gain": 1.0})
    f = {x["name"]: x for x in st.figures}
    assert f["zero"]["ideal"] == pytest.approx(44.3, rel=1e-9)
    assert f["gain"]["ideal"] == pytest.approx(1.0, rel=1e-9)
    assert st.error["max_relative"] < 0.02 and not st.warnings


def test_outer_lag_thesis():
    st = realize(
        TOPOLOGIES["lossy_integrator"], "outer", {"gain": 50, "pole": 0.1}, fixed={"C300": 22e-6}
    )
    ideal = _ideal(st)
    assert ideal["R300"] == pytest.approx(454.5e3, rel=2e-4)
    assert ideal["R305"] == pytest.approx(9.09e3, rel=1e-3)
    assert ideal["R307"] / ideal["R311"] == pytest.approx(50)  # eq. 5.32
    assert _chosen(st)["R300"] == 453e3 and _chosen(st)["R305"] == 9.09e3


def test_summer_thesis():
    st = realize(TOPOLOGIES["summing_difference"], "sum", {"gain_m": 1.015})
    ideal = _ideal(st)
    assert ideal["R5"] == pytest.approx(66.67e3, rel=1e-3) and ideal["R2"] == pytest.approx(1015)


def test_input_stage_thesis():
    st = realize(TOPOLOGIES["input_subtractor"], "in", {"gain_p1": 0.32})
    ideal = _ideal(st)
    assert ideal["R2"] == pytest.approx(3.2e3, rel=1e-3) and ideal["R3"] == pytest.approx(
        4.7e3, rel=2e-3
    )
    assert ideal["R4"] == 10e3


def test_gain_stage_and_inner_summer_thesis():
    st = realize(TOPOLOGIES["gain_offset"], "k", {"K": 10})
    assert _ideal(st) == {"R319": 10e3, "R321": 1e3, "R322": 1e3, "R323": 10e3}
    st = realize(TOPOLOGIES["inner_summer"], "sum", {})
    assert set(_ideal(st).values()) == {1e3}


def test_hysteresis_thesis():
    st = realize(TOPOLOGIES["hysteresis_comparator"], "h", {"width": 0.5 * 53.33e-3})
    assert _ideal(st)["R8"] == pytest.approx(1072.3, abs=0.1)
    f = {x["name"]: x["realized"] for x in st.figures}
    assert f["threshold_high"] - f["threshold_low"] == pytest.approx(f["width"])


def test_bandpass_thesis():
    st = realize(
        TOPOLOGIES["bandpass_gain"],
        "bp",
        {"gain": 50, "f_low": 100, "f_high": 12e3},
        series={"C": "E24"},
    )
    ideal = _ideal(st)
    assert ideal["R404"] == pytest.approx(50e3) and ideal["C402"] == pytest.approx(
        265.3e-12, rel=1e-3
    )
    assert _chosen(st)["C402"] == 270e-12 and _chosen(st)["C404"] == 1.6e-6
    assert _chosen(st)["R408"] == _chosen(st)["R404"]  # matched pair


def test_differentiator_thesis_and_phase_margin():
    st = realize(TOPOLOGIES["differentiator"], "d", {"tau": 25e-3, "pole": 2 * math.pi * 16e3})
    assert _ideal(st)["R1"] == pytest.approx(25e3) and _chosen(st)["R2"] == 10.0
    topo = TOPOLOGIES["differentiator"]
    thesis_model = {"A_OL": 1778279, "GBW": 1778279 * 20}  # eq. 4.15: pole at 20 Hz
    pm = topo.phase_margin(st.values, thesis_model)
    assert pm == pytest.approx(49.6, abs=0.5)  # fig. 4.8: 49.6 deg
    assert topo.phase_margin({**st.values, "R2": 1e-3}, thesis_model) < 5  # fig. 4.5: unstable


def test_rl_compensation_thesis():
    st = realize(
        TOPOLOGIES["rl_compensation"],
        "rl",
        {"gain": 25e-3 * 0.2 / 16.44e-3, "pole": 2 * math.pi * 100},
    )
    ideal = _ideal(st)
    assert ideal["R4"] == pytest.approx(304.1, abs=0.1)
    assert ideal["C1"] == pytest.approx(5.23e-6, rel=1e-3)  # the thesis prints 5.14 µF
    assert ideal["R2"] == pytest.approx(288.5, abs=0.2)  # condition 2 of ch. 4.6 (thesis 291.8)
    assert st.warnings and "better pair" in st.warnings[0]


def test_reference_divider_from_the_stated_range():
    st = realize(TOPOLOGIES["reference_divider"], "ref", {"v_min": 3.92, "v_max": 4.70})
    ideal = _ideal(st)
    assert ideal["R1"] == pytest.approx(384.6, abs=0.1) and ideal["R3"] == pytest.approx(
        5025.6, abs=0.1
    )


def test_sallen_key_and_lowpasses():
    st = realize(TOPOLOGIES["sallen_key_lowpass"], "sk", {"f0": 20e3})
    f = {x["name"]: x["ideal"] for x in st.figures}
    assert f["w0"] == pytest.approx(2 * math.pi * 20e3) and f["Q"] == pytest.approx(
        1 / math.sqrt(2)
    )
    st = realize(TOPOLOGIES["rc_lowpass"], "lp", {"f_c": 100}, series={"C": "E24"})
    assert _chosen(st)["C401"] == 160e-9
    st = realize(TOPOLOGIES["shelf_lowpass"], "dac", {"gain": 5 / 3.3, "f_c": 1750})
    assert _ideal(st)["R402"] == pytest.approx(5151.5, abs=0.1) and _chosen(st)["C400"] == 18e-9


def test_warning_names_a_better_pair():
    st = realize(
        TOPOLOGIES["lossy_integrator"],
        "o",
        {"gain": 50, "pole": 0.1},
        fixed={"C300": 22e-6},
        series={"R": "E12"},
        limit=0.01,
    )
    assert st.warnings and "better pair" in st.warnings[0]


# -- sizing rules --------------------------------------------------------------------------------
def test_sizing_current_controller():
    r = run_rule(
        "hysteresis_width_max",
        {"Vcc": 24, "f_min": 1e3, "I_min": [0, 30]},
        {"R_L": 0.2, "L0": 16.44e-3},
    )
    assert r.results["dI_max"][0] == pytest.approx(0.727, abs=1e-3)
    assert r.results["dI_max"][1] == pytest.approx(0.5458, abs=1e-3)  # thesis prints 541.6 mA
    t = run_rule(
        "switching_table",
        {"Vcc": 24, "dI": 0.5, "gaps": [4e-3], "inductances": [16.44e-3]},
        {"R_L": 0.2},
    )
    assert t.results["F_sw"][0] == pytest.approx(1459.9, abs=0.1)
    assert run_rule("input_gain", {"G_i": 6}, {"H0": 53.33e-3}).results["Kin"] == pytest.approx(
        0.32, abs=1e-4
    )
    assert run_rule("hysteresis_divider", {"dI": 0.5, "R7": 200e3}, {"H0": 53.33e-3}).results[
        "R8"
    ] == pytest.approx(1072.3, abs=0.1)
    b = run_rule(
        "bootstrap",
        {
            "Qg": 170e-9,
            "I_R": 0.1,
            "t_rr": 12.5e-9,
            "I_DR": 2e-3,
            "V_B": 12,
            "R_GS": 4.7e3,
            "F_aux": 50e3,
            "dV_BS": 0.1,
        },
    )
    assert b.results["C_min"] == pytest.approx(2.61e-6, abs=0.01e-6) and b.results["each"] == 5.6e-6
    c = run_rule(
        "bulk_capacitance",
        {
            "I_mean": 21,
            "T_s": 0.47e-3,
            "dV": 0.5,
            "I_rms": 21.25,
            "ESR": 17e-3,
            "n": 6,
            "C_each": 2200e-6,
        },
    )
    assert c.results["C_min"] == pytest.approx(10e-3, rel=0.02) and c.results["P"] == pytest.approx(
        1.28, abs=0.005
    )
    i = run_rule(
        "coil_current",
        {"M": 30, "Yg": 5e-3},
        {"g": 9.8, "N": 150, "A": 25e-4, "mu0": 1.2566370614e-6},
    )
    assert i.results["i"] == pytest.approx(20.4, abs=0.05)


def test_sizing_estimator():
    f = run_rule(
        "slope_fit",
        {"Vcc": 24, "gaps": [2e-3, 3e-3, 4e-3, 5e-3]},
        {"L_slope": -2.56, "L_int": 0.0271},
    )
    assert f.results["a"] == pytest.approx(194690, rel=1e-5) and f.results["b"] == pytest.approx(
        676, abs=0.5
    )
    assert f.results["a_inv"] == pytest.approx(5.136e-6, rel=1e-3) and f.results[
        "b_inv"
    ] == pytest.approx(-3.472e-3, rel=1e-3)
    t = run_rule(
        "differentiator_tau",
        {"V_half": 2.5, "L_min": 14.9e-3, "Vcc": 24},
        {"H0": 53.33e-3, "tau": 25e-3},
    )
    assert t.results["tau_max"] == pytest.approx(29.1e-3, abs=0.05e-3) and t.results["ok"]
    p = run_rule(
        "compensation_pole", {"f_fund_max": 1632.35, "harmonics": 5, "f_pole": 16e3, "C1": 1e-6}
    )
    assert es.nearest(p.results["R2"], "E96") == 10.0
    r = run_rule(
        "rl_compensation_ratio", {"f_c": 100, "R3": 1e3}, {"tau": 25e-3, "R_L": 0.2, "L0": 16.44e-3}
    )
    assert r.results["ratio"] == pytest.approx(0.304, abs=1e-3)
    e = run_rule(
        "estimator_resolution",
        {"Vcc": 24, "dI": 0.5, "L_a": 22.64e-3, "Yg_b": 2.1e-3, "v_op": 2.5, "gain": 50},
        {
            "H0": 53.3e-3,
            "L_slope": -2.56,
            "L_int": 0.0271,
            "f_adc": 25e3,
            "adc_bits": 12,
            "v_adc": 3.3,
        },
    )
    assert e.results["dF"] == pytest.approx(44.8, abs=0.15) and e.results["dV"] == pytest.approx(
        96e-6, abs=1e-6
    )
    assert e.results["G_min"] == 9 and round(e.results["G_max"]) == 60 and e.results["ok"]


def test_every_rule_is_listed():
    assert len(RULES) == 13
    with pytest.raises(ValueError, match="missing input"):
        run_rule("input_gain", {}, {})
