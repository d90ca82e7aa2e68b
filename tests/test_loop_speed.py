"""The short cuts of the loop designs (issue 17) give what the long ways give.

* ``loops.stability_margins_gain`` (python-control's gain margin written out, to skip importing
  control) against ``control.stability_margins`` itself, and ``loops.nyquist_count`` (the
  argument principle) against ``control.nyquist_response``, on the UNMdP loops and the shipped
  designs' loops;
* the settling bisection that stops once the rounded gain is known against the full bisection
  to 1e-5 in log K (the algorithm as it was, written out below) on monotone targets;
* the memoised step figures and the inner design computed once against fresh computations;
* the circuits' formula cache (``circuits/formulas.py``) against sympy's ``lambdify``, bit for bit,
  and a corrupt entry read as a miss.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import control
import numpy as np
import pytest

from maglev_design.circuits import formulas
from maglev_design.lti import TransferFunction
from maglev_design.synthesis import loops
from maglev_design.synthesis.gain_rules import GainRule, settling_gain
from maglev_design.synthesis.lead import lead_network

ROOT = Path(__file__).resolve().parent.parent
G_IL = TransferFunction((0.32 / 0.05333,), (0.01644 / 0.2, 1.0))
H = TransferFunction((0.025 * 194690 * 0.05333,), (1e-3, 1.0))
NET = lead_network(math.radians(65), 200.0, 2)


def ei_loop(M: float) -> TransferFunction:  # UNMdP eq. 3.55, 2.32, 4.47 (as tests/test_loops.py)
    plant = TransferFunction((-1.2013 * math.sqrt(30 / M),), (1.0, 0.0, -4900.0))
    return NET.transfer_function(1.0) * G_IL * plant * H


@pytest.fixture(scope="module")
def ei_run():
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec

    return run(load_spec(ROOT / "specs" / "ei_levitator.yaml"))


def shipped_loops(ei_run):
    """``(L, K, sign)`` of every inner and outer case loop of the four E-I designs."""
    out = []
    for name in ("analog_inner", "digital_inner"):
        law = ei_run.designs[name].loop
        for case in (law.nominal, *law.cases):
            point = next(p for p in _inner_points(ei_run, name) if p.name == case.name)
            L = law.network.transfer_function(1.0) * point.forward * point.feedback
            out.append((L, law.K, law.sign))
    return out


def _inner_points(ei_run, name):
    from maglev_design.synthesis.loop_run import _inner

    ds = next(d for d in ei_run.spec.designs if d.name == name)
    cases = tuple(ei_run.cases)
    return _inner(ds, ei_run.nominal, cases).points


def test_gain_margin_is_python_controls(ei_run):
    cases = [(ei_loop(M) * (-s * K)) for M in (1, 30) for s in (-1, 1) for K in (0.3, 10, 40)]
    cases += [L * (-s * K) for L, K, s in shipped_loops(ei_run)]
    cases += [
        TransferFunction((1.0,), (1.0, 3.0, 3.0, 1.0)),  # 1/(s+1)^3: GM 8 at sqrt(3) rad/s
        TransferFunction((2.0,), (1.0, 1.0, 0.0)),  # no phase crossing: inf
        TransferFunction((1.0, 2.0), (1.0, 0.5, 4.0, 0.0)),
    ]
    for L in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = control.stability_margins(L.to_control())[0]
        got = loops.stability_margins_gain(L)
        assert got == ref or (math.isinf(got) and math.isinf(ref)), L
    assert loops.stability_margins_gain(cases[-3]) == pytest.approx(8.0)


def _control_count(L: TransferFunction, K: float, sign: int) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        resp = control.nyquist_response(
            (L * (-sign * K)).to_control(), warn_encirclements=False, warn_nyquist=False
        )
    return int(round(float(np.squeeze(resp.count))))


@pytest.mark.parametrize("M", [1, 30])
@pytest.mark.parametrize("sign", [-1, 1])
def test_nyquist_count_is_python_controls_encirclement_count(M, sign):
    L = ei_loop(M)
    w = loops.gain_window(L, sign)
    edges = [] if w.empty else [w.low, w.high]
    for K in np.logspace(-1, 2.5, 9):
        if any(abs(math.log(K / e)) < 0.02 for e in edges):
            continue  # on a window edge the curve passes through the critical point
        assert _control_count(L, K, sign) == loops.nyquist_count(L, K, sign).N, K


def test_nyquist_count_of_the_shipped_loops_is_python_controls(ei_run):
    for L, K, s in shipped_loops(ei_run):
        c = loops.nyquist_count(L, K, s)
        assert (c.P, c.N, c.Z) == (1, -1, 0)  # the thesis' count: one unstable plant pole
        assert _control_count(L, K, s) == c.N


def _full_bisection(window, sign, meets, gain: GainRule) -> float:
    """``settling_gain`` as it was before the early stop (bisection to 1e-5 in log K)."""
    from maglev_design.synthesis.gain_rules import _meeting_top

    lo, hi = window.intervals[0]
    hi = hi if hi < math.inf else max(lo, 1.0) * 1e6
    top = _meeting_top(window, lo, hi, sign, meets, gain)
    bottom = max(lo, top * 1e-9) * (1 + 1e-9)
    if meets(bottom, sign):
        k = bottom
    else:
        a, b = bottom, top
        while b / a > 1 + 1e-5:
            m = math.sqrt(a * b)
            a, b = (a, m) if meets(m, sign) else (m, b)
        k = b
    if gain.digits:
        step = 10 ** (math.floor(math.log10(k)) - gain.digits + 1)
        rounded = math.ceil(k / step - 1e-9) * step
        k = rounded if meets(rounded, sign) else k
    return k


@pytest.mark.parametrize("digits", [None, 1, 2, 3])
def test_settling_bisection_stops_early_with_the_same_gain(digits):
    from maglev_design.laws.loop import GainWindow

    rng = np.random.default_rng(17)
    window = GainWindow(((0.0, 197.5),))  # the analog outer window of the E-I spec
    gain = GainRule("settling", settling_time=0.75, overshoot=0.01, digits=digits)
    thresholds = [*np.exp(rng.uniform(math.log(1e-3), math.log(120.0), 40)), 50.0, 4.9999, 5.0]
    saved = 0
    for k_star in thresholds:
        fast_calls, full_calls = [], []

        def meets(k, s, k_star=k_star, calls=fast_calls):
            calls.append(k)
            return k >= k_star

        def meets_full(k, s, k_star=k_star, calls=full_calls):
            calls.append(k)
            return k >= k_star

        fast = settling_gain(window, 1, meets, gain)
        assert fast == _full_bisection(window, 1, meets_full, gain), k_star
        assert len(fast_calls) <= len(full_calls)
        saved += len(full_calls) - len(fast_calls)
    assert (saved > 0) == (digits is not None)


def test_step_figures_are_memoised_and_equal_the_modal_solution():
    from maglev_design.synthesis.step_figures import modal_step_figures, step_response_figures

    T = TransferFunction((-2352.0 * 1.5,), (1.0, 2352.0 + 44.84, 1.5e6, 3e7))
    first = step_response_figures(T)
    assert step_response_figures(T) is first
    assert first == modal_step_figures(T)
    assert step_response_figures(T, band=0.05) == modal_step_figures(T, band=0.05)


def test_the_inner_design_is_computed_once_per_run(monkeypatch):
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec
    from maglev_design.synthesis import loop_run

    calls = []
    real = loop_run._design_inner
    monkeypatch.setattr(
        loop_run, "_design_inner", lambda ds, *a: calls.append(ds.name) or real(ds, *a)
    )
    monkeypatch.setattr(loop_run, "_INNER_MEMO", [])
    r = run(load_spec(ROOT / "specs" / "ei_levitator.yaml"))
    assert sorted(calls) == ["analog_inner", "digital_inner"]
    assert r.designs["analog_outer"].loop.inner is r.designs["analog_inner"].loop
    # a fresh run (new objects) designs again, and to the same law
    calls.clear()
    again = run(load_spec(ROOT / "specs" / "ei_levitator.yaml"))
    assert sorted(calls) == ["analog_inner", "digital_inner"]
    assert again.designs["digital_outer"].loop.Kint == r.designs["digital_outer"].loop.Kint == 5


# -- the circuits' formula cache ------------------------------------------------------------------
def _topologies():
    from maglev_design.circuits.stages import TOPOLOGIES

    return [TOPOLOGIES[n] for n in sorted(TOPOLOGIES)]


def test_cached_formulas_evaluate_like_lambdify_bit_for_bit(tmp_path, monkeypatch):
    import sympy as sp

    from maglev_design.circuits.stages import base

    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("MAGLEV_PRECOMPUTED", "0")  # the disk cache under test, not the shipped one
    monkeypatch.setattr(base, "_COMPILED", {})
    rng = np.random.default_rng(3)
    checked = 0
    for topo in _topologies():
        names = sorted(topo.parts)
        values = {r: float(10 ** rng.uniform(-8, 5)) for r in names}
        sources = {k: float(rng.uniform(0.1, 5)) for k in topo.sources}
        if topo.signal:
            num, den = sp.fraction(sp.cancel(topo.symbolic_tf()))
            s = sp.Symbol("s")
            args = [sp.Symbol(r, positive=True) for r in names]
            tf = topo._compiled()[0]
            for poly, formula in zip((num, den), tf, strict=True):
                ref = sp.lambdify(args, sp.Poly(poly, s).all_coeffs(), "math")
                vals = [values[r] for r in names]
                assert formula(*vals) == ref(*vals), topo.name  # the same floats, bit for bit
                checked += 1
        if topo.sources:
            expr = topo.symbolic_nodes()[topo.output]
            dc = sp.cancel(expr.subs(sp.Symbol("s"), 0)) if expr.has(sp.Symbol("s")) else expr
            if not dc.has(sp.zoo, sp.nan, sp.oo):
                args = [sp.Symbol(r, positive=True) for r in [*names, *topo.sources]]
                ref = sp.lambdify(args, dc, "math")
                vals = [values[r] for r in names] + [sources[k] for k in topo.sources]
                assert topo._node_function(topo.output)(*vals) == ref(*vals), topo.name
                checked += 1
    assert checked >= 10
    assert len(list((tmp_path / "formulas").glob("*.json"))) >= checked


@pytest.mark.parametrize(
    "content",
    [
        "not json",
        json.dumps({"format": 1, "key": "other", "args": ["R1"], "texts": ["R1"], "listed": False}),
        "KEY:__import__('os').system('false')",
        "KEY:R1.__class__",
        "KEY:(lambda: 1)()",
        "KEY:R1 +",
    ],
)
def test_a_corrupt_formula_entry_is_a_miss(tmp_path, monkeypatch, content):
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    what = {"circuit": "test", "formula": "x"}
    key = formulas._key(what)
    path = tmp_path / "formulas" / f"{key}.json"
    path.parent.mkdir(parents=True)
    if content.startswith("KEY:"):
        text = content[4:]
        content = json.dumps(
            {"format": 1, "key": key, "args": ["R1"], "texts": [text], "listed": False}
        )
    path.write_text(content)
    derived = []

    def derive():
        derived.append(1)
        return formulas.Formula(("R1",), ("2*R1",))

    f = formulas.cached(what, derive)
    assert derived == [1] and f(3.0) == 6.0
    assert json.loads(path.read_text())["texts"] == ["2*R1"]  # rewritten
    assert formulas.cached(what, derive)(4.0) == 8.0 and derived == [1]  # now a hit


def test_a_warm_formula_cache_needs_no_sympy(tmp_path):
    """A second process realises every stage's response from the cache without importing sympy."""
    code = (
        "import sys\n"
        "from maglev_design.circuits.stages import TOPOLOGIES\n"
        "for n in sorted(TOPOLOGIES):\n"
        "    t = TOPOLOGIES[n]\n"
        "    if t.signal:\n"
        "        t.response({r: 1e3 if r[0] == 'R' else 1e-7 for r in t.parts})\n"
        "print('sympy' in sys.modules)\n"
    )
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(tmp_path), "MAGLEV_PRECOMPUTED": "0"}
    run = [sys.executable, "-c", code]
    first = subprocess.run(run, env=env, capture_output=True, text=True, check=True, cwd=ROOT)
    second = subprocess.run(run, env=env, capture_output=True, text=True, check=True, cwd=ROOT)
    assert first.stdout.strip() == "True"
    assert second.stdout.strip() == "False"


def test_the_differentiator_feedback_factor_is_kept_bit_for_bit(tmp_path, monkeypatch):
    from maglev_design.circuits.stages import TOPOLOGIES

    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("MAGLEV_PRECOMPUTED", "0")  # the disk cache under test, not the shipped one
    topo = TOPOLOGIES["differentiator"]
    values = {"C1": 1e-6, "R1": 24.9e3, "R2": 22.1, "U1": 0.0}
    values = {k: v for k, v in values.items() if k in topo.parts}
    fresh = topo._beta(values)
    first, again = topo.beta(values), topo.beta(values)  # computed and kept, then read back
    assert list(first) == list(again) == [list(fresh[0]), list(fresh[1])]
    (entry,) = (tmp_path / "formulas").glob("*.json")
    entry.write_text('{"format": 1, "key": "x", "numbers": [["1.0"]]}')  # corrupt: a miss
    assert topo.beta(values) == first
    other = topo.beta({**values, "R2": 33.2})
    assert other != first  # keyed by the part values
