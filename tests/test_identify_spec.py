"""The ``measurements`` section, ``maglev identify`` and fitted parameters flowing into designs.

Reads only the repository's specs/ and temporary files.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import yaml

from maglev_design.cli import identify as identify_cli
from maglev_design.errors import SpecError
from maglev_design.identify import identify
from maglev_design.spec.load import load_spec

ROOT = Path(__file__).resolve().parent.parent

BASE = {
    "name": "rig",
    "parameters": {
        "La": {"value": -2.0, "unit": "H/m"},
        "Lb": {"value": 0.03, "unit": "H"},
        "R": {"value": 0.2, "unit": "ohm"},
    },
    "plant": {"transfer_function": {"num": ["1/R"], "den": ["Lb/R", 1]}},
    "measurements": {
        "tables": {
            "ind": {
                "source": "UNMdP table 2.1",
                "columns": {
                    "Yg": {"unit": "mm", "values": [0, 1, 2, 3, 4, 5, 6.5, 8.23, ".inf"]},
                    "L": {
                        "unit": "mH",
                        "values": [76.45, 33.42, 22.64, 18.8, 16.44, 14.9, 14.4, 12.4, 8.89],
                    },
                },
            }
        },
        "fits": {
            "line": {
                "table": "ind",
                "model": "inductance_linear",
                "x": "Yg",
                "y": "L",
                "range": ["2 mm", "5 mm"],
                "yields": {"a": "La", "b": "Lb"},
                "expect": {"a": -2.56, "b": 0.027},
            },
        },
    },
}


def _spec(tmp_path: Path, data: dict, name: str = "rig.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _with(path: str, value, data: dict | None = None) -> dict:
    data = json.loads(json.dumps(data or BASE))
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value
    return data


# ------------------------------------------------------------------ the reference specs
@pytest.fixture(scope="module")
def mls():
    return identify(load_spec(ROOT / "specs" / "inteco_mls.yaml"))


@pytest.fixture(scope="module")
def ei():
    return identify(load_spec(ROOT / "specs" / "ei_levitator.yaml"))


def _value(ident, fit, method, name):
    return ident.report(fit).result(method).parameter(name)


def test_mls_spec_reproduces_the_thesis_averages(mls):
    for fit, names in [
        ("static_actuator", ["uMIN", "x3MIN", "ki", "ci"]),
        ("dynamic_actuator", ["ki", "fi"]),
        ("force_printed_pairs", ["FemP1", "FemP2"]),
        ("ki", ["value"]),
    ]:
        for name in names:
            assert _value(mls, fit, "thesis", name).matches, (fit, name)
    printed = mls.report("time_constant_printed_pairs").result("thesis")
    assert printed.parameter("fiP1").matches and not printed.parameter("fiP2").matches
    assert any("0.02085" in n for n in printed.notes)


def test_mls_spec_pairwise_methods(mls):
    tc = mls.report("time_constant").result("thesis")
    assert tc.parameter("P1").matches  # 0.00121
    assert tc.parameter("P2").value == pytest.approx(0.02835, abs=2e-5)
    assert tc.parameter("P1").target == "fip1"
    assert any("cannot determine" in w for w in tc.warnings)
    force = mls.report("force").result("thesis")
    assert force.parameter("P2").value == pytest.approx(0.0067046, rel=2e-3)
    assert force.parameter("P1").target == "Femp1"
    ls = mls.report("force").result("least_squares")
    assert ls.r2 > 0.99 and ls.parameter("P1").stderr > 0


def test_ei_spec_reproduces_eq_2_20_and_eq_4_3_4_4(ei):
    line = ei.report("inductance_line").result("least_squares")
    assert line.parameter("a").matches and line.parameter("b").matches
    assert len(line.y) == 4 and any("left out" in n for n in ei.report("inductance_line").notes)
    slope = ei.report("slope_line").result("least_squares")
    assert all(slope.parameter(n).matches for n in ("a", "b", "a_inv", "b_inv"))
    law = ei.report("slope_inductance").result("least_squares")
    assert law.parameter("b").matches  # 0.0271
    gap_law = ei.report("inductance_gap_law").result("least_squares")
    assert len(gap_law.y) == 8  # the 0 mm row cannot enter L_inf + k/Yg, the infinite gap can


def test_reference_specs_use_no_fit_by_default():
    for name in ("inteco_mls", "ei_levitator"):
        spec = load_spec(ROOT / "specs" / f"{name}.yaml")
        assert spec.measurements is not None and spec.measurements.used == ()
        assert not identify(spec).used


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize(
    ("path", "value", "key", "message"),
    [
        (
            "measurements.tables.ind.columns.L.values",
            [1, 2, 3],
            "measurements.tables.ind.columns.L.values",
            "3 values",
        ),
        (
            "measurements.fits.line.model",
            "cubic_spline",
            "measurements.fits.line.model",
            "unknown model",
        ),
        ("measurements.fits.line.x", "gap", "measurements.fits.line.x", "no column 'gap'"),
        ("measurements.fits.line.table", "nope", "measurements.fits.line.table", "no table"),
        (
            "measurements.tables.ind.columns.Yg.values",
            [0, 1, "2 mH", 3, 4, 5, 6, 7, 8],
            "measurements.tables.ind.columns.Yg.values.2",
            "expected a length",
        ),
        (
            "measurements.tables.ind.columns.Yg.unit",
            "s",
            "measurements.fits.line.x",
            "needs length",
        ),
        (
            "measurements.fits.line.yields",
            {"a": "Lb"},
            "measurements.fits.line.yields.a",
            "unit mismatch",
        ),
        (
            "measurements.fits.line.yields",
            {"q": "La"},
            "measurements.fits.line.yields.q",
            "no parameter 'q'",
        ),
        ("measurements.fits.line.degree", 2, "measurements.fits.line.degree", "not an option"),
        ("measurements.fits.line.use", "maybe", "measurements.fits.line.use", "expected false"),
        (
            "measurements.fits.line.use",
            "thesis",
            "measurements.fits.line.use",
            "least_squares only",
        ),
        (
            "measurements.fits.line.range",
            ["5 mm", "2 mm"],
            "measurements.fits.line.range",
            "min must be below",
        ),
    ],
)
def test_bad_measurements_are_spec_errors_with_line_and_key(tmp_path, path, value, key, message):
    with pytest.raises(SpecError) as exc:
        load_spec(_spec(tmp_path, _with(path, value)))
    problems = exc.value.problems
    assert any(p.key == key and message in p.message and p.line for p in problems), problems
    assert exc.value.exit_code == 2


def test_every_problem_of_the_section_in_one_error(tmp_path):
    data = _with("measurements.tables.ind.columns.L.values", [1, 2])
    data = _with("measurements.fits.other", {"table": "ind", "model": "nope"}, data)
    with pytest.raises(SpecError) as exc:
        load_spec(_spec(tmp_path, data))
    assert len(exc.value.problems) == 2


# ------------------------------------------------------------------ CLI
def test_identify_cli_prints_every_fit(tmp_path, capsys):
    assert identify_cli.main(_spec(tmp_path, BASE), (), json=False, plot=None) == 0
    text = capsys.readouterr().out
    assert "Fit line: inductance_linear" in text and "-2.558 H/m" in text and "R² 0.9605" in text


def test_identify_cli_json_document(tmp_path, capsys):
    assert identify_cli.main(_spec(tmp_path, BASE), (), json=True, plot=None) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"schema_version", "spec", "identification"} <= set(doc)
    res = doc["identification"]["fits"]["line"]["results"]["least_squares"]
    assert res["parameters"]["a"]["matches_thesis"] is True and res["r2"] == pytest.approx(
        0.96053, abs=1e-4
    )
    json.dumps(doc, allow_nan=False)


def test_identify_cli_fit_that_cannot_be_done_exits_1(tmp_path, capsys):
    data = _with("measurements.fits.line.range", ["2 mm", "2.5 mm"])
    assert identify_cli.main(_spec(tmp_path, data), (), json=False, plot=None) == 1
    assert "too few points" in capsys.readouterr().err


def test_identify_cli_bad_spec_exits_2(tmp_path, capsys):
    data = _with("measurements.fits.line.model", "nope")
    assert identify_cli.main(_spec(tmp_path, data), (), json=False, plot=None) == 2
    assert "rig.yaml:" in capsys.readouterr().err


def test_identify_cli_plot(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert identify_cli.main(_spec(tmp_path, BASE), (), json=False, plot=tmp_path / "figs") == 0
    assert (tmp_path / "figs" / "line.png").stat().st_size > 1000


def test_identify_cli_plot_without_matplotlib_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert identify_cli.main(_spec(tmp_path, BASE), (), json=False, plot=tmp_path / "figs") == 2
    assert "matplotlib" in capsys.readouterr().err


# ------------------------------------------------------------------ fitted values in the design
def test_fitted_values_replace_typed_ones_only_with_use(tmp_path):
    from maglev_design.emit.document import build_document
    from maglev_design.pipeline import run

    typed = run(load_spec(_spec(tmp_path, BASE)))
    assert typed.nominal.values["Lb"] == 0.03
    used_spec = load_spec(_spec(tmp_path, _with("measurements.fits.line.use", True)))
    used = run(used_spec)
    assert used.nominal.values["Lb"] == pytest.approx(0.027148, abs=1e-9)
    assert used.nominal.values["La"] == pytest.approx(-2.558, abs=1e-9)
    assert used.nominal.linear.poles[0].real == pytest.approx(-0.2 / 0.027148, rel=1e-6)
    doc = build_document(used)
    assert doc["identification"]["used"]["Lb"]["fit"] == "line"
    assert any("parameter Lb" in n and "from fit 'line'" in n for n in doc["notes"])
    assert doc["parameters"]["Lb"] == pytest.approx(0.027148, abs=1e-9)


def test_used_fit_that_cannot_be_done_stops_the_design(tmp_path):
    from maglev_design.identify import IdentificationError
    from maglev_design.pipeline import run

    data = _with(
        "measurements.fits.line.use",
        True,
        _with("measurements.fits.line.range", ["2 mm", "2.5 mm"]),
    )
    with pytest.raises(IdentificationError, match="too few points"):
        run(load_spec(_spec(tmp_path, data)))
