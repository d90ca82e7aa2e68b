"""Issue 19, one test per reported failure: each failed (traceback, hang or wrong exit 0) before.

The catalogue of many hostile inputs run through the CLI is ``test_hostile_catalogue.py``; the
fuzz is ``test_hostile_fuzz.py``.  Here each bullet of the issue that concerns the spec, the model
and the synthesis is reproduced and its fix checked against numbers recomputed independently.
"""

from __future__ import annotations

import csv
import io
import math
import time

import numpy as np
import pytest
from conftest import INTECO, line_of, run_cli, without_designs

from maglev_design.errors import DesignError
from maglev_design.lti import TransferFunction, require_sampleable

LINEAR = "name: lin\nplant:\n  transfer_function: {{{plant}}}\n"


def write(tmp_path, text: str, name: str = "h.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def inteco(also: tuple[str, ...] = ()) -> str:
    return without_designs(INTECO.read_text(encoding="utf-8"), also)


def only_line(err: str) -> str:
    lines = [x for x in err.splitlines() if x.strip() and not x.endswith(": invalid")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# -- a zero or improper plant: refused by validate and design (was: ZeroDivisionError; exit 0) --
@pytest.mark.parametrize(
    ("plant", "message"),
    [
        ("num: [0], den: [1, 3, 2]", "the transfer function is zero"),
        ("num: [0, 0], den: [1, -4900]", "the transfer function is zero"),
        ("num: [1, 2, 3], den: [1, 3]", "numerator degree 2 is above the denominator degree 1"),
        ("zeros: [-1, -2], poles: [-3], gain: 2", "numerator degree 2 is above"),
        ("zeros: [], poles: [-1, -2], gain: 0", "finite nonzero"),
    ],
)
def test_zero_or_improper_plant_is_a_spec_error(tmp_path, plant, message):
    path = write(tmp_path, LINEAR.format(plant=plant) + "designs:\n  pd: {kind: pd}\n")
    for args in (("validate", path), ("design", "--json", "--no-cache", path)):
        code, out, err = run_cli(*args)
        assert code == 2, (args, err)
        assert out == "" or args[0] == "validate"
        assert only_line(err).startswith(f"error: {path}:3: plant.transfer_function: ")
        assert message in err


def test_state_space_shapes_are_checked_by_validate(tmp_path):
    text = (
        "name: ss\nplant:\n  state_space: {A: [[0, 1], [2, 3]], B: [[0], [1], [3]], C: [[1, 0]]}\n"
    )
    code, _, err = run_cli("validate", write(tmp_path, text))
    assert code == 2
    assert "plant.state_space: inconsistent state-space shapes A(2, 2) B(3, 1)" in only_line(err)


def test_a_derived_constant_that_cannot_be_evaluated_fails_validate(tmp_path):
    text = (
        "name: d\nparameters:\n  a: {value: 1}\nderived:\n  k: 1/(a - a)\n"
        "plant:\n  transfer_function: {num: [k], den: [1, 1]}\n"
    )
    code, _, err = run_cli("validate", write(tmp_path, text))
    assert code == 2
    assert only_line(err).endswith(":5: derived.k: cannot evaluate: division by zero")


def test_gain_at_a_zero_of_the_loop_is_a_design_error():
    from maglev_design.synthesis.rootlocus_geometry import gain_at

    loop = TransferFunction((1.0, 1.0), (1.0, 2.0, 0.0))  # (s + 1) / (s (s + 2)): zero at -1
    # away from the zero the magnitude criterion holds: |K L| = 1 at -1 + 1j, K = |s||s+2|/|s+1|
    point = -1 + 1j
    assert gain_at(loop, point) == pytest.approx(abs(point) * abs(point + 2) / abs(point + 1))
    with pytest.raises(DesignError, match="no finite gain"):
        gain_at(loop, -1.0 + 0j)


# -- a sample time far beyond the plant's time constants (was: SVD did not converge) ------------
def test_require_sampleable_at_the_overflow_boundary():
    require_sampleable([70.0, -70.0], 10.0)  # exp(700) = 1.01e304 is still a double
    assert math.isfinite(math.exp(700.0))
    with pytest.raises(DesignError, match=r"use T below 10 s"):
        require_sampleable([70.0, -70.0], 10.01)
    require_sampleable([-1e6], 1e9)  # stable poles only decay: exp(-1e15) = 0, no overflow


@pytest.mark.parametrize("sample_time", ["1e3 s", "1e9 s"])
def test_huge_sample_time_is_a_design_error_naming_the_design(tmp_path, sample_time):
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec

    text = inteco().replace("designs: {}", "") + (
        "designs:\n  sf:\n    kind: state_feedback\n    plane: z\n    overshoot: 80 %\n"
        f"    settling_time: 0.3 s\n    extra_poles: {{multiple: 10}}\n    sample_time: {sample_time}\n"
    )
    path = write(tmp_path, text)
    result = run(load_spec(path))
    exc = result.designs["sf"]
    assert isinstance(exc, DesignError) and exc.design == "sf"
    # the unstable pole of the linearised INTECO model, recomputed with numpy from A
    A = np.asarray(result.nominal.linear.ss.A)
    p = max(np.linalg.eigvals(A).real)
    assert 30 < p < 50  # sqrt(2 g / Femp2) = 54 rad/s is the pure force law; the coil lowers it
    assert f"its pole at {p:.6g} 1/s" in exc.reason
    assert f"use T below {700 / p:.3g} s" in exc.reason
    code, out, err = run_cli("design", "--json", "--no-cache", path)
    assert code == 1 and "Traceback" not in err
    assert (
        f"design 'sf' cannot be met: the sample time T = {float(sample_time.split()[0]):g} s" in err
    )


# -- measurements: numbers beyond the float range and infinities (was: OverflowError, ValueError)
HUGE = "1" + "0" * 400


@pytest.mark.parametrize(
    ("old", "new", "key", "message"),
    [
        (
            "values: [0.0000, 0.0007,",
            f"values: [{HUGE}, 0.0007,",
            "measurements.tables.sensor.columns.x1.values.0",
            "the number of about 401 digits is beyond the floating-point range",
        ),
        (
            "expect: {uMIN: 0.04697,",
            "expect: {uMIN: -.inf,",
            "measurements.fits.static_actuator.expect.uMIN",
            "a printed value must be a finite number, got -inf",
        ),
        (
            "expect: {uMIN: 0.04697,",
            f"expect: {{uMIN: {HUGE},",
            "measurements.fits.static_actuator.expect.uMIN",
            "beyond the floating-point range",
        ),
    ],
)
def test_measurement_numbers_out_of_range_are_located(tmp_path, old, new, key, message):
    text = INTECO.read_text(encoding="utf-8")
    assert old in text
    path = write(tmp_path, text.replace(old, new, 1))
    code, _, err = run_cli("validate", path)
    assert code == 2
    line = line_of(text, old)
    assert only_line(err).startswith(f"error: {path}:{line}: {key}: ")
    assert message in err


# -- the equilibrium: no hang, no real part of a complex root ---------------------------------------
def test_a_number_beyond_the_double_range_in_the_dynamics_is_refused_at_once(tmp_path):
    text = inteco().replace("x2: -Fem/m + g", "x2: -Fem/m + g + 1e-300*exp(1e6)")
    path = write(tmp_path, text)
    start = time.monotonic()
    code, _, err = run_cli("validate", path)
    assert time.monotonic() - start < 20  # it was 178 s in sympy.solve
    assert code == 2
    line = line_of(text, "1e-300*exp(1e6)")
    # 1e-300 * e^1e6 = 10^(1e6 / ln 10 - 300) = 3.03e433994
    exponent = 1e6 / math.log(10) - 300
    mantissa = 10 ** (exponent - math.floor(exponent))
    assert only_line(err).startswith(f"error: {path}:{line}: model.dynamics.x2: ")
    assert f"{mantissa:.5f}E+{math.floor(exponent)}" in err
    assert "beyond the floating-point range" in err


def test_a_complex_equilibrium_is_not_made_real(tmp_path):
    """``log(x1 - 2*x10)`` is the log of a negative number at x1 = x10: no real equilibrium."""
    text = inteco().replace("x2: -Fem/m + g", "x2: -Fem/m + g*log(x1 - 2*x10)")
    code, out, err = run_cli("validate", write(tmp_path, text))
    assert code == 2
    assert "operating_point.solve: no equilibrium: f(x, u) = 0 has no real solution" in err
    assert "(the numerical solver found only the complex root x3 = " in err


def test_the_numerical_fallback_refuses_a_complex_root_and_checks_the_residual():
    import sympy

    from maglev_design.model.equilibrium import _numerical_roots
    from maglev_design.spec.schema import OperatingPoint

    x = sympy.Symbol("x")
    op = OperatingPoint((), ("x",), (("x", 2.0),))
    # the only root is 2 + 0.001j: its real part 2 is not an equilibrium (residual 0.001j)
    notes = []
    assert _numerical_roots([x - 2 - sympy.I * sympy.Float(1e-3)], [x], op, notes) == []
    assert notes == ["the numerical solver found only the complex root x = 2+0.001j"]
    # a real root is kept, and it satisfies the equation: x^2 = 2
    ((root,),) = [tuple(r.values()) for r in _numerical_roots([x**2 - 2], [x], op)]
    assert root == pytest.approx(math.sqrt(2), rel=1e-12)


def test_sympy_solve_runs_under_a_time_budget_and_falls_back(monkeypatch):
    """With a 1 ms budget sympy.solve cannot finish; nsolve from the guesses finds the same
    operating point, which the force balance m g = x3^2 (Femp1/Femp2) exp(-x1/Femp2) gives."""
    import gc

    from maglev_design.model.plant import PlantBuilder
    from maglev_design.spec.load import load_spec

    monkeypatch.setenv("MAGLEV_SOLVE_SECONDS", "0.001")
    spec = load_spec(INTECO)
    # no collection during the solve: a SIGALRM that lands in a gc callback (a plugin's, in a
    # full run) is "ignored" there and the solve would finish without its time-out
    gc.disable()
    try:
        eq = PlantBuilder(spec).at().equilibrium
    finally:
        gc.enable()
    v = spec.values()
    x3 = math.sqrt(v["m"] * v["g"] * v["Femp2"] / v["Femp1"] * math.exp(v["x10"] / v["Femp2"]))
    assert eq.values["x3"] == pytest.approx(x3, rel=1e-9)
    assert eq.values["u"] == pytest.approx((x3 - v["ci"]) / v["ki"], rel=1e-9)
    assert any("MAGLEV_SOLVE_SECONDS" in n for n in eq.notes)


def test_the_solve_budget_is_read_from_the_environment(monkeypatch):
    from maglev_design.model.equilibrium import SOLVE_SECONDS, solve_budget

    monkeypatch.setenv("MAGLEV_SOLVE_SECONDS", "2.5")
    assert solve_budget() == 2.5
    for bad in ("abc", "-1", "inf", "0"):
        monkeypatch.setenv("MAGLEV_SOLVE_SECONDS", bad)
        assert solve_budget() == SOLVE_SECONDS


def test_an_exponentially_growing_expression_chain_is_refused(tmp_path):
    chain = "".join(f"    e{i}: (e{i - 1} + x1)*(e{i - 1} - x1)\n" for i in range(1, 40))
    text = inteco().replace("  expressions:\n", "  expressions:\n    e0: x1\n" + chain, 1)
    text = text.replace("    x1: x2\n", "    x1: x2 + 1e-30*e39\n", 1)
    path = write(tmp_path, text)
    start = time.monotonic()
    code, _, err = run_cli("validate", path)
    assert time.monotonic() - start < 20  # sympy did not finish within minutes before
    assert code == 2
    # size is additive in the names: s_k = 2 s_(k-1) + c, with c the nodes of the step itself
    from maglev_design.spec.expr import inlined_size, parse_expression

    c = inlined_size(parse_expression("(e + x1)*(e - x1)").tree, {"e": 0})
    sizes = [1]
    for _ in range(39):
        sizes.append(2 * sizes[-1] + c)
    first = next(k for k, s in enumerate(sizes) if s > 20_000)
    assert f"model.expressions.e{first}: expression too large" in err
    assert f"({sizes[first]:,} nodes; at most 20,000)" in err


# -- minor ones ---------------------------------------------------------------------------------------
def test_a_reference_of_the_wrong_dimension_is_refused(tmp_path):
    from maglev_design.sim.reference import parse_reference

    with pytest.raises(ValueError, match="'5 kg' is a mass; the output is in m"):
        parse_reference("5 kg", {}, "m")
    assert float(parse_reference("8mm + 1 mm*step(50 ms)", {}, "m")(0.06)) == pytest.approx(0.009)
    assert float(parse_reference("5 kg", {})(0.0)) == 5.0  # without a unit to check: as before


def test_identify_without_measurements_prints_an_error_line(tmp_path):
    path = write(tmp_path, LINEAR.format(plant="num: [1], den: [1, 1]"))
    code, out, err = run_cli("identify", path)
    assert code == 2 and out == ""
    assert err.startswith(f"error: {path}: no 'measurements' fits to identify")


# -- limits before the work ---------------------------------------------------------------------------
def test_a_huge_simulated_time_is_refused_before_allocating(monkeypatch):
    from maglev_design.sim.integrate import MAX_SIM_STEPS, _bounded_steps

    assert _bounded_steps(1.0, 1e-3, 1) == 1000
    with pytest.raises(ValueError, match="MAGLEV_MAX_SIM_STEPS") as exc:
        _bounded_steps(1e9, 2.42e-4, 1)
    assert f"above the limit of {MAX_SIM_STEPS:,} steps" in str(exc.value)
    monkeypatch.setenv("MAGLEV_MAX_SIM_STEPS", "100")
    with pytest.raises(ValueError, match="1e\\+03 integration steps"):
        _bounded_steps(1.0, 1e-2, 10)  # 100 samples of 10 substeps each


def test_a_huge_sweep_grid_is_refused_naming_the_limit(monkeypatch):
    from maglev_design.sim.sweep import MAX_GRID_POINTS, Axis, grid_points

    axes = [Axis("a", np.zeros(100_000)), Axis("b", np.zeros(100_000))]
    with pytest.raises(ValueError, match="MAGLEV_MAX_GRID_POINTS") as exc:
        grid_points(axes)
    assert (
        f"100000 x 100000 = 10,000,000,000 points, above the limit of {MAX_GRID_POINTS:,}"
        in str(exc.value)
    )
    monkeypatch.setenv("MAGLEV_MAX_GRID_POINTS", "3")
    assert grid_points([Axis("a", np.array([1.0, 2.0, 3.0]))])["a"].tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="above the limit of 3"):
        grid_points([Axis("a", np.zeros(2)), Axis("b", np.zeros(2))])


# -- escaping of emitted text formats -----------------------------------------------------------------
HOSTILE = (
    "*/ int evil; /*",
    "a\nb",
    "a\r\n.include /etc/passwd",
    'q"uote',
    "back\\slash",
    "ä µ Ω",
    "x\x00y",
)


@pytest.mark.parametrize("text", HOSTILE)
def test_spice_comment_stays_one_line(text):
    from maglev_design.circuits import spice
    from maglev_design.circuits.stages import TOPOLOGIES

    values = {"R401": 10e3, "C401": 160e-9}
    net = spice.netlist(TOPOLOGIES["rc_lowpass"], values, title=text).splitlines()
    plain = spice.netlist(TOPOLOGIES["rc_lowpass"], values, title="x").splitlines()
    assert net[0].startswith("* ") and "\x00" not in net[0] and "\r" not in net[0]
    assert net[1:] == plain[1:]  # the title stayed in its comment line: no card was added


@pytest.mark.parametrize("text", HOSTILE)
def test_bom_csv_round_trips_hostile_text(text):
    from maglev_design.emit.components import bom_csv

    doc = {"stages": [{"name": text, "components": [{"ref": text, "value": 1e3, "unit": "ohm"}]}]}
    rows = list(csv.reader(io.StringIO(bom_csv(doc))))
    assert len(rows) == 2  # header and the one part: a newline or quote did not split the row
    assert rows[1][0] == text and rows[1][1] == text


@pytest.mark.parametrize("text", HOSTILE + ("<script>alert(1)</script>", "a | b"))
def test_report_markdown_and_html_escape_hostile_text(text):
    import html
    from html.parser import HTMLParser

    from maglev_design.emit.report import _Doc

    d = _Doc()
    d.heading(text)
    d.table(["name"], [[text]], title="t")
    md = "\n".join(d.md)
    heading, header, rule, row = (x for x in md.splitlines() if x.startswith(("#", "|")))
    assert heading.startswith("## ") and row.startswith("| ") and row.endswith(" |")
    assert row.count(" | ") == 0 or "\\|" in row  # a '|' in the cell is escaped
    page = "".join(d.h)
    assert "<script>" not in page
    found = []

    class Cells(HTMLParser):
        def handle_data(self, data):
            found.append(data)

    Cells().feed(page)
    assert html.unescape(html.escape(text)) in "".join(found) or "\x00" in text


@pytest.mark.parametrize(
    "failure", [np.linalg.LinAlgError("SVD did not converge"), OverflowError("math range error")]
)
def test_a_numerical_failure_in_a_synthesis_becomes_a_design_error(tmp_path, monkeypatch, failure):
    """Whatever numerical routine fails inside a synthesis, the run keeps the other designs and
    reports this one with its key and the routine's message (the CLI then exits 1)."""
    import maglev_design.synthesis.run as synthesis_run
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec

    real = synthesis_run.run_design

    def flaky(ds, nominal, cases):
        if ds.name == "b":
            raise failure
        return real(ds, nominal, cases)

    monkeypatch.setattr(synthesis_run, "run_design", flaky)
    text = LINEAR.format(plant="num: [5000], den: [1, 0, -4900]") + (
        "designs:\n  a: {kind: pd, overshoot: 20 %, settling_time: 0.5 s}\n"
        "  b: {kind: pd, overshoot: 20 %, settling_time: 0.5 s}\n"
    )
    result = run(load_spec(write(tmp_path, text)))
    assert not isinstance(result.designs["a"], DesignError)
    exc = result.designs["b"]
    assert isinstance(exc, DesignError) and exc.design == "b"
    assert f"numerical failure ({type(failure).__name__}: {failure})" in exc.reason
