"""The numbers of issue 2: spec -> operating point -> linear model -> G(s), through the core and the CLI.

Reference values (copied here; the tests never read the shared folder):

* ESPE 2011, INTECO MLS, thesis ch. 1-2 and annex A -- DIGEST "Linearisation at x1 = 8 mm
  (checked)": x3 = 0.2840 A, u = 0.1540, a21 = 1458.6, a23 = -68.8819, a31 = 0, a33 = -31.0685,
  b3 = 76.0068, G(s) = -5235 / (s^3 + 31.07 s^2 - 1459 s - 45320), poles +-38.19, -31.07.
* UNMdP 2022, E-I rig -- DIGEST "State model at x1o = 4 mm" (eq. 2.31-2.32): u0 = sqrt(Mg/K)*x1o
  = 16.32 A at 30 kg; Gp(M) = -sqrt(30/M) * 1.201/(s^2 - 4900), poles +-70 rad/s; G_iL(s) =
  6/(1 + s/12.17) (eq. 3.55); H_estim = 259.6/(1 + s/1000) V/m (eq. 4.47).

Tolerances are half a unit of the last printed digit.  Re-linearisations after ``--set`` are
compared with the closed forms of the thesis, computed here independently of the model layer.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import EI, INTECO, run_cli, run_cli_cached

from maglev_design.lti import StateSpace
from maglev_design.model.linearize import transfer_function
from maglev_design.model.plant import PlantBuilder
from maglev_design.spec.load import load_spec

# ESPE table 1.11 (the spec's parameter names)
ESPE = dict(
    m=0.0448,
    g=9.78,
    Femp1=0.120133,
    Femp2=6.705e-3,
    fip1=1.21e-3,
    fip2=2.835e-2,
    ci=-0.09276,
    ki=2.44643,
)
# UNMdP ch. 2: N 150, A 25 cm^2, g = 9.8 in eq. 2.31/2.32
EI_P = dict(N=150, A=25e-4, mu0=1.2566370614e-6, g=9.8, Y0=4e-3)


def espe_hand(x1: float, p: dict = ESPE) -> dict:
    """ESPE closed forms at position x1 (Ec. 1.1-1.5 linearised by hand)."""
    m, g, F1, F2, f1, f2, ci, ki = (
        p[k] for k in ("m", "g", "Femp1", "Femp2", "fip1", "fip2", "ci", "ki")
    )
    x3 = math.sqrt(m * g * F2 / F1 * math.exp(x1 / F2))
    u = (x3 - ci) / ki
    a21 = x3**2 * F1 / (m * F2**2) * math.exp(-x1 / F2)
    a23 = -2 * x3 * F1 / (m * F2) * math.exp(-x1 / F2)
    a33 = -f2 / f1 * math.exp(x1 / f2)
    b3 = ki * f2 / f1 * math.exp(x1 / f2)
    # G = a23*b3 / ((s^2 - a21)(s - a33))
    den = [1.0, -a33, -a21, a21 * a33]
    return dict(x3=x3, u=u, a21=a21, a23=a23, a33=a33, b3=b3, num=[a23 * b3], den=den)


def ei_hand(M: float, Y0: float = EI_P["Y0"]) -> dict:
    """E-I closed forms (UNMdP eq. 2.31-2.32): a21 = 2g/Y0, b = -2 sqrt(g Kf/M)/Y0."""
    g = EI_P["g"]
    Kf = EI_P["N"] ** 2 * EI_P["mu0"] * EI_P["A"] / 4
    return dict(
        Kf=Kf, u0=math.sqrt(M * g / Kf) * Y0, a21=2 * g / Y0, b=-2 * math.sqrt(g * Kf / M) / Y0
    )


def close(actual: float, expected: float, printed_digits_tol: float) -> bool:
    return abs(actual - expected) <= printed_digits_tol


# -- the core ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def inteco_builder() -> PlantBuilder:
    return PlantBuilder(load_spec(INTECO))


@pytest.fixture(scope="module")
def ei_builder() -> PlantBuilder:
    return PlantBuilder(load_spec(EI))


def test_inteco_digest_numbers(inteco_builder):
    point = inteco_builder.at()
    op = point.equilibrium.values
    A, B, C, D = point.linear.ss.arrays()
    assert op["x1"] == pytest.approx(0.008) and op["x2"] == 0
    assert close(op["x3"], 0.2840, 5e-5)
    assert close(op["u"], 0.1540, 5e-5)
    assert close(A[1, 0], 1458.6, 0.05)
    assert close(A[1, 2], -68.8819, 5e-5)
    assert A[2, 0] == 0.0  # a31 is exactly 0 at the equilibrium (round-off zeroed)
    assert close(A[2, 2], -31.0685, 5e-5)
    assert close(B[2, 0], 76.0068, 5e-5)
    assert (
        A[0].tolist() == [0.0, 1.0, 0.0]
        and C.tolist() == [[1.0, 0.0, 0.0]]
        and D.tolist() == [[0.0]]
    )
    tf = point.linear.tf.monic()
    assert len(tf.num) == 1 and close(tf.num[0], -5235, 0.5)
    assert tf.den[0] == 1.0
    for got, want, tol in zip(tf.den[1:], (31.07, -1459, -45320), (0.005, 0.5, 5), strict=True):
        assert close(got, want, tol)
    poles = sorted(p.real for p in point.linear.poles)
    assert all(abs(p.imag) < 1e-9 for p in point.linear.poles)
    for got, want in zip(poles, (-38.19, -31.07, 38.19), strict=True):
        assert close(got, want, 0.005)
    assert point.linear.gain_sign == -1 and not point.linear.stable


def test_inteco_matches_hand_formulas(inteco_builder):
    point = inteco_builder.at()
    h = espe_hand(0.008)
    A, B, _, _ = point.linear.ss.arrays()
    assert point.equilibrium.values["x3"] == pytest.approx(h["x3"], rel=1e-12)
    assert point.equilibrium.values["u"] == pytest.approx(h["u"], rel=1e-12)
    assert A[1, 0] == pytest.approx(h["a21"], rel=1e-12)
    assert A[1, 2] == pytest.approx(h["a23"], rel=1e-12)
    assert A[2, 2] == pytest.approx(h["a33"], rel=1e-12)
    assert B[2, 0] == pytest.approx(h["b3"], rel=1e-12)
    np.testing.assert_allclose(point.linear.tf.monic().den, h["den"], rtol=1e-10)
    np.testing.assert_allclose(point.linear.tf.monic().num, h["num"], rtol=1e-10)


def test_ei_digest_numbers(ei_builder):
    point = ei_builder.at()
    assert close(point.equilibrium.values["i"], 16.32, 0.005)
    assert (
        point.equilibrium.values["Yg"] == pytest.approx(0.004)
        and point.equilibrium.values["v"] == 0
    )
    for M, at_mass in (("30", point), ("1", ei_builder.at({"M": 1.0}))):
        tf = at_mass.linear.tf.monic()
        assert close(
            tf.num[0], -math.sqrt(30 / float(M)) * 1.201, 0.0005 * math.sqrt(30 / float(M))
        )
        np.testing.assert_allclose(tf.den, [1, 0, -4900], atol=1e-9)
        assert sorted(p.real for p in at_mass.linear.poles) == pytest.approx([-70, 70], abs=1e-9)
    blocks = ei_builder.at().blocks
    G_iL, H = blocks["current_controller"], blocks["estimator"]
    assert close(G_iL.num[-1] / G_iL.den[-1], 6, 5e-4)  # DC gain 6 A/V (eq. 3.55)
    assert close(G_iL.poles()[0].real, -12.17, 0.005)
    assert close(H.num[-1] / H.den[-1], 259.6, 0.05)  # 259.6 V/m (eq. 4.47)
    assert H.poles()[0].real == pytest.approx(-1000)


def test_ei_matches_hand_formulas(ei_builder):
    for M in (1.0, 15.0, 30.0):
        point = ei_builder.at({"M": M})
        h = ei_hand(M)
        A, B, _, _ = point.linear.ss.arrays()
        assert point.values["Kf"] == pytest.approx(h["Kf"], rel=1e-12)
        assert point.equilibrium.values["i"] == pytest.approx(h["u0"], rel=1e-12)
        assert A[1, 0] == pytest.approx(h["a21"], rel=1e-12)
        assert B[1, 0] == pytest.approx(h["b"], rel=1e-12)


def test_inteco_override_position_core(inteco_builder):
    point = inteco_builder.at({"x10": 0.006})
    h = espe_hand(0.006)
    A, B, _, _ = point.linear.ss.arrays()
    assert point.equilibrium.values["x1"] == 0.006
    assert point.equilibrium.values["x3"] == pytest.approx(h["x3"], rel=1e-12)
    assert (A[1, 0], A[1, 2], A[2, 2], B[2, 0]) == pytest.approx(
        (h["a21"], h["a23"], h["a33"], h["b3"]), rel=1e-12
    )


@pytest.mark.parametrize(
    "item, value",
    [("x10=6mm", 0.006), ("x10=0.006", 0.006), ("x10=6 mm", 0.006), ("x10=0.6 cm", 0.006)],
)
def test_override_parsing_position(item, value):
    assert load_spec(INTECO, [item]).values()["x10"] == pytest.approx(value, rel=1e-12)


@pytest.mark.parametrize("item", ["M=15", "M=15kg", "M=15 kg", "M=15000 g"])
def test_override_parsing_mass(item):
    assert load_spec(EI, [item]).values()["M"] == pytest.approx(15.0, rel=1e-12)


# -- through the CLI (copies of the shipped specs without their designs: the numbers of issue 2 only) --
def _json(*args) -> dict:
    code, out, err = run_cli(*args)
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize("item", ["x10=6mm", "x10=0.006"])
def test_cli_set_position_relinearises(lin_specs, item):
    doc = _json("design", lin_specs["inteco"], "--json", "--set", item)
    h = espe_hand(0.006)
    lm = doc["linear_model"]
    assert doc["overrides"] == [item]
    assert doc["parameters"]["x10"] == pytest.approx(0.006)
    assert doc["operating_point"]["x3"] == pytest.approx(h["x3"], rel=1e-12)
    assert doc["operating_point"]["u"] == pytest.approx(h["u"], rel=1e-12)
    assert lm["A"][1][0] == pytest.approx(h["a21"], rel=1e-12)
    assert lm["A"][1][2] == pytest.approx(h["a23"], rel=1e-12)
    assert lm["A"][2][2] == pytest.approx(h["a33"], rel=1e-12)
    assert lm["B"][2][0] == pytest.approx(h["b3"], rel=1e-12)
    np.testing.assert_allclose(lm["transfer_function"]["den"], h["den"], rtol=1e-10)
    np.testing.assert_allclose(lm["transfer_function"]["num"], h["num"], rtol=1e-10)


@pytest.mark.parametrize("item", ["M=15", "M=15kg"])
def test_cli_set_mass_relinearises(lin_specs, item):
    doc = _json("design", lin_specs["ei"], "--json", "--set", item)
    h = ei_hand(15.0)
    lm = doc["linear_model"]
    assert doc["parameters"]["M"] == 15.0
    assert doc["operating_point"]["i"] == pytest.approx(h["u0"], rel=1e-12)
    assert lm["A"][1][0] == pytest.approx(h["a21"], rel=1e-12)
    assert lm["B"][1][0] == pytest.approx(h["b"], rel=1e-12)
    # Gp(M) = -sqrt(30/M) * 1.201/(s^2 - 4900)
    assert lm["transfer_function"]["num"][0] == pytest.approx(
        -math.sqrt(2) * 1.201, abs=0.0005 * math.sqrt(2)
    )
    # the cases are linearised at their own masses, whatever --set M says
    assert {c["name"]: c["parameters"]["M"] for c in doc["cases"]} == {"light": 1.0, "rated": 30.0}


def test_cli_json_inteco_numbers(lin_specs):
    code, out, err = run_cli_cached("design", str(lin_specs["inteco"]), "--json")
    assert code == 0, err
    doc = json.loads(out)
    lm = doc["linear_model"]
    assert lm["states"] == ["x1", "x2", "x3"] and lm["inputs"] == ["u"] and lm["outputs"] == ["x1"]
    assert close(doc["operating_point"]["x3"], 0.2840, 5e-5)
    assert close(doc["operating_point"]["u"], 0.1540, 5e-5)
    assert close(lm["A"][1][0], 1458.6, 0.05) and close(lm["A"][1][2], -68.8819, 5e-5)
    assert lm["A"][2][0] == 0 and close(lm["A"][2][2], -31.0685, 5e-5)
    assert close(lm["B"][2][0], 76.0068, 5e-5)
    tf = lm["transfer_function"]
    assert tf["dt"] is None and tf["den"][0] == 1.0 and close(tf["num"][0], -5235, 0.5)
    assert [
        close(a, b, t)
        for a, b, t in zip(tf["den"][1:], (31.07, -1459, -45320), (0.005, 0.5, 5), strict=True)
    ] == [True] * 3
    assert [p[1] for p in lm["poles"]] == [0.0, 0.0, 0.0]
    assert [round(p[0], 2) for p in lm["poles"]] == [-38.19, -31.07, 38.19]
    assert lm["gain_sign"] == -1 and lm["stable"] is False
    assert doc["units"]["x10"] == "m" and doc["parameters"]["x10"] == 0.008


def test_cli_json_ei_numbers_and_cases(lin_specs):
    code, out, err = run_cli_cached("design", str(lin_specs["ei"]), "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert close(doc["operating_point"]["i"], 16.32, 0.005)
    cases = {c["name"]: c for c in doc["cases"]}
    assert set(cases) == {"light", "rated"}
    for name, M in (("light", 1.0), ("rated", 30.0)):
        c = cases[name]
        assert c["parameters"] == {"M": M}
        tf = c["linear_model"]["transfer_function"]
        k = math.sqrt(30 / M)
        assert close(tf["num"][0], -k * 1.201, 0.0005 * k)
        assert tf["den"] == pytest.approx([1, 0, -4900], abs=1e-9)
        assert [round(p[0], 6) for p in c["linear_model"]["poles"]] == [-70, 70]
        assert c["operating_point"]["i"] == pytest.approx(ei_hand(M)["u0"], rel=1e-12)
    blocks = doc["blocks"]
    g = blocks["current_controller"]
    assert close(g["num"][-1] / g["den"][-1], 6, 5e-4) and close(g["poles"][0][0], -12.17, 0.005)
    assert (g["input_unit"], g["output_unit"]) == ("V", "A")
    e = blocks["estimator"]
    assert close(e["num"][-1] / e["den"][-1], 259.6, 0.05) and e["poles"] == [[-1000.0, 0.0]]


def test_cli_human_inteco_numbers(lin_specs):
    code, out, err = run_cli_cached("design", str(lin_specs["inteco"]))
    assert code == 0, err
    for text in (
        "8 mm",
        "284 mA",
        "0.15399",
        "1458.6",
        "-68.882",
        "-31.068",
        "76.007",
        "G(s) = -5235.5 / (s³ + 31.068 s² - 1458.6 s - 45317)",
        "= -5235 / ((s + 38.19)(s + 31.07)(s - 38.19))",
        "poles: -38.192, -31.068, 38.192",
    ):
        assert text in out, text


def test_cli_human_ei_numbers(lin_specs):
    code, out, err = run_cli_cached("design", str(lin_specs["ei"]))
    assert code == 0, err
    for text in (
        "16.32 A",
        "4900",
        "-1.2013",
        "G(s) = -1.2013 / (s² - 4900)",
        "poles: -70, 70",
        "-6.58 / ((s + 70)(s - 70))",
        "-12.165",
        "259.57",
    ):
        assert text in out, text


def test_cli_symbolic_shows_closed_form(lin_specs):
    code, out, err = run_cli("design", lin_specs["inteco"], "--symbolic")
    assert code == 0, err
    row = next(line for line in out.splitlines() if " a21 " in line)
    for part in ("Femp1", "x3**2", "exp(-x1/Femp2)"):
        assert part in row
    code, plain, _ = run_cli("design", lin_specs["inteco"])
    assert "a21" not in plain  # only with --symbolic
    doc = _json("design", lin_specs["inteco"], "--json")
    sym = doc["linear_model"]["symbolic"]
    assert "Femp1" in sym["a21"] and "x3**2" in sym["a21"] and "exp(-x1/Femp2)" in sym["a21"]
    assert "a31" in sym and "b3" in sym  # a31 is zero only at the equilibrium


# -- the transfer-function route against python-control --------------------------------------------
def _control_tf(ss: StateSpace):
    import control

    A, B, C, D = ss.arrays()
    G = control.ss2tf(control.ss(A, B[:, [0]], C[[0], :], D[[0], [0]]))
    num = np.trim_zeros(np.asarray(G.num[0][0], dtype=float), "f")
    den = np.asarray(G.den[0][0], dtype=float)
    return num / den[0], den / den[0]


def _assert_same_tf(ss: StateSpace) -> None:
    ours = transfer_function(ss).monic()
    num2, den2 = _control_tf(ss)
    np.testing.assert_allclose(ours.den, den2, rtol=1e-7, atol=1e-9 * np.max(np.abs(den2)))
    n = max(len(ours.num), len(num2))
    a = np.concatenate([np.zeros(n - len(ours.num)), ours.num])
    b = np.concatenate([np.zeros(n - len(num2)), num2])
    np.testing.assert_allclose(a, b, rtol=1e-7, atol=1e-8 * max(1.0, float(np.max(np.abs(b)))))
    p1 = np.sort_complex(np.roots(ours.den))
    p2 = np.sort_complex(np.linalg.eigvals(ss.arrays()[0]))
    np.testing.assert_allclose(p1, p2, rtol=1e-6, atol=1e-8)


def test_tf_route_against_control_for_the_specs(inteco_builder, ei_builder):
    for builder in (inteco_builder, ei_builder):
        _assert_same_tf(builder.at().linear.ss)
    _assert_same_tf(ei_builder.at({"M": 1.0}).linear.ss)


def _random_systems(seed: int = 20240611, count: int = 12):
    rng = np.random.default_rng(seed)
    for k in range(count):
        n = int(rng.integers(1, 5))
        A = rng.normal(size=(n, n)) * 3
        shift = max(e.real for e in np.linalg.eigvals(A))
        A = (
            A - (shift + 0.5) * np.eye(n) if k % 2 == 0 else A + (abs(shift) + 0.5) * np.eye(n)
        )  # stable / unstable
        B = rng.normal(size=(n, 1))
        C = rng.normal(size=(1, n))
        D = rng.normal(size=(1, 1)) if k % 3 == 0 else np.zeros((1, 1))
        yield k, StateSpace(A, B, C, D)


@pytest.mark.parametrize(
    "k, ss", list(_random_systems()), ids=lambda v: str(v) if isinstance(v, int) else ""
)
def test_tf_route_against_control_random(k, ss):
    stable = all(p.real < 0 for p in ss.poles())
    assert stable == (k % 2 == 0)
    _assert_same_tf(ss)


# -- linear plants given directly -------------------------------------------------------------------
LINEAR_SPECS = {
    "tf": (
        """\
name: lin_tf
parameters:
  k: {value: 2, unit: "1"}
  a: 3
plant:
  transfer_function: {num: [k], den: [1, a, k]}
""",
        [2.0],
        [1.0, 3.0, 2.0],
        [-2, -1],
    ),
    "zpk": (
        """\
name: lin_zpk
parameters:
  w: 2 rad/s
plant:
  transfer_function:
    zeros: [-1]
    poles: [0, -3, [-1, w]]
    gain: 5
""",
        [5.0, 5.0],
        [1.0, 5.0, 11.0, 15.0, 0.0],
        [-3, -1 - 2j, -1 + 2j, 0],
    ),
    "ss": (
        """\
name: lin_ss
parameters:
  m: 2 kg
  c: 6
  k: {value: 8, unit: N/m}
plant:
  state_space:
    A: [[0, 1], [-k/m, -c/m]]
    B: [[0], [1/m]]
    C: [[1, 0]]
""",
        [0.5],
        [1.0, 3.0, 4.0],
        [-1.5 - math.sqrt(7) / 2 * 1j, -1.5 + math.sqrt(7) / 2 * 1j],
    ),
}


@pytest.mark.parametrize("form", list(LINEAR_SPECS))
def test_linear_plant_given_directly(tmp_path, form):
    text, num, den, poles = LINEAR_SPECS[form]
    path = tmp_path / f"{form}.yaml"
    path.write_text(text, encoding="utf-8")
    point = PlantBuilder(load_spec(path)).at()
    tf = point.linear.tf.monic()
    assert point.equilibrium is None
    np.testing.assert_allclose(tf.num, num, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tf.den, den, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        sorted(point.linear.poles, key=lambda p: (round(p.real, 9), p.imag)), poles, atol=1e-9
    )
    doc = _json("design", path, "--json")
    lm = doc["linear_model"]
    np.testing.assert_allclose(lm["transfer_function"]["num"], num, atol=1e-12)
    np.testing.assert_allclose(lm["transfer_function"]["den"], den, atol=1e-12)
    np.testing.assert_allclose(
        lm["poles"], [[p.real, p.imag] for p in map(complex, poles)], atol=1e-9
    )
    if form == "ss":
        assert lm["A"] == [[0.0, 1.0], [-4.0, -3.0]] and lm["B"] == [[0.0], [0.5]]


# -- dotted overrides of design fields ----------------------------------------------------------------
DESIGN_SPEC = """\
name: lin_with_design
parameters:
  k: 2
plant:
  transfer_function: {num: [k], den: [1, 3, 2]}
designs:
  pd:
    kind: pd
    overshoot: 20 %
    settling_time: 1 s
"""


def test_dotted_override_reaches_the_design(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text(DESIGN_SPEC, encoding="utf-8")
    assert load_spec(path).designs[0].options["overshoot"] == pytest.approx(0.2)
    spec = load_spec(path, ["designs.pd.overshoot=70%", "designs.pd.settling_time=0.5 s", "k=3"])
    (pd,) = spec.designs
    assert pd.name == "pd" and pd.kind == "pd"
    assert pd.options["overshoot"] == pytest.approx(0.7)
    assert pd.options["settling_time"] == pytest.approx(0.5)
    assert spec.values()["k"] == 3
    code, out, err = run_cli("validate", path, "--set", "designs.pd.overshoot=70%")
    assert code == 0 and "ok" in out, err
    # an out-of-range value set on the command line is reported at the line of the field
    code, out, err = run_cli("validate", path, "--set", "designs.pd.overshoot=170%")
    assert code == 2 and out == ""
    assert f"{path}:9: designs.pd.overshoot: must be between 0 and 1" in err
