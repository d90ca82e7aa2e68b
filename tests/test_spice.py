"""Every stage's ngspice netlist against its realised (derived) response.

AC stages: the simulated response with the op-amp models (ideal VCVS and one-pole MCP660,
126 dB / 60 MHz) within 0.1 dB and 1° of the realised transfer function over the stage's band; the
differentiator, whose closed loop the op-amp shapes near its compensation pole (fig. 4.9), is
compared with the ideal model over its band and with the derived finite-gain closed loop for the
one-pole model.  Comparator: the transient thresholds within 1 %.  Divider: the operating point.
Skipped only when ngspice is not installed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from maglev_design.circuits import ngspice, spice
from maglev_design.circuits.stages import TOPOLOGIES
from maglev_design.circuits.stages.base import Response, realize

pytestmark = pytest.mark.skipif(not ngspice.available(), reason="ngspice is not installed")

AC_CASES = [
    ("inverting_lead", {"zero": 44.3, "pole": 902.1, "gain": 1.0}, {"method": "thesis"}),
    ("lossy_integrator", {"gain": 50, "pole": 0.1}, {}),
    ("rl_compensation", {"gain": 0.304, "pole": 2 * math.pi * 100}, {}),
    ("summing_difference", {"gain_m": 1.015}, {}),
    ("input_subtractor", {"gain_p1": 0.32}, {}),
    ("inner_summer", {}, {}),
    ("gain_offset", {"K": 10}, {}),
    ("sallen_key_lowpass", {"f0": 20e3}, {}),
    ("bandpass_gain", {"gain": 50, "f_low": 100, "f_high": 12e3}, {}),
    ("rc_lowpass", {"f_c": 100}, {}),
    ("shelf_lowpass", {"gain": 5 / 3.3, "f_c": 1750}, {}),
    ("differentiator", {"tau": 25e-3, "pole": 2 * math.pi * 16e3}, {}),
]


def _compare(st, topo, model, reference: Response):
    b = st.band
    net = spice.netlist(
        topo.with_parts(set(st.values)),
        st.values,
        opamp=model,
        band_hz=(b[0] / (2 * math.pi), b[1] / (2 * math.pi)),
        points=8,
    )
    f, h = ngspice.ac_response(net)
    ratio = h / reference.at(2 * math.pi * f)
    return float(np.max(np.abs(20 * np.log10(np.abs(ratio))))), float(
        np.max(np.abs(np.degrees(np.angle(ratio))))
    )


@pytest.mark.parametrize("name,targets,options", AC_CASES, ids=[c[0] for c in AC_CASES])
def test_ac_stage_matches_ngspice(name, targets, options):
    topo = TOPOLOGIES[name]
    st = realize(topo, name, targets, options=options)
    realized = Response(tuple(st.realized["num"]), tuple(st.realized["den"]))
    models = ("ideal",) if name == "differentiator" else ("ideal", "one_pole")
    for model in models:
        db, deg = _compare(st, topo, model, realized)
        assert db < 0.1 and deg < 1.0, (model, db, deg)


def test_differentiator_one_pole_matches_the_derived_closed_loop():
    topo = TOPOLOGIES["differentiator"]
    st = realize(topo, "d", {"tau": 25e-3, "pole": 2 * math.pi * 16e3})
    s, A = sp.Symbol("s"), sp.Symbol("A")
    a0, gbw = spice.MCP660["A_OL"], spice.MCP660["GBW"]
    expr = sp.diff(topo.symbolic_nodes("finite")["out"], sp.Symbol("Vin", positive=True))
    expr = expr.subs(A, a0 / (1 + s * a0 / (2 * math.pi * gbw)))
    expr = expr.subs({sp.Symbol(k, positive=True): v for k, v in st.values.items()})
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    model = Response(
        tuple(float(c) for c in sp.Poly(num, s).all_coeffs()),
        tuple(float(c) for c in sp.Poly(den, s).all_coeffs()),
    )
    st2 = realize(topo, "d", {"tau": 25e-3, "pole": 2 * math.pi * 16e3})
    st2 = type(st2)(**{**st2.__dict__, "band": (2 * math.pi * 10, 2 * math.pi * 100e3)})
    db, deg = _compare(st2, topo, "one_pole", model)
    assert db < 0.1 and deg < 1.0


def test_hysteresis_thresholds_in_ngspice():
    topo = TOPOLOGIES["hysteresis_comparator"]
    st = realize(topo, "h", {"width": 0.5 * 53.33e-3})
    figs = {f["name"]: f["realized"] for f in st.figures}
    falling, rising = ngspice.hysteresis_thresholds(spice.netlist(topo, st.values))
    # output falls (5 V -> 0) when the input rises through the upper threshold, and back
    assert falling == pytest.approx(figs["threshold_high"], rel=0.01)
    assert rising == pytest.approx(figs["threshold_low"], rel=0.01)
    assert falling - rising == pytest.approx(figs["width"], rel=0.01)


def test_reference_divider_operating_point():
    topo = TOPOLOGIES["reference_divider"]
    st = realize(topo, "r", {"v_min": 3.92, "v_max": 4.70})
    op = ngspice.operating_point(spice.netlist(topo, st.values))
    figs = {f["name"]: f["realized"] for f in st.figures}
    assert op["v(top)"] == pytest.approx(figs["v_max"], rel=1e-6)
    assert op["v(bot)"] == pytest.approx(figs["v_min"], rel=1e-6)
