"""The bad-input catalogue: every broken spec or option fails cleanly through the CLI.

For each case: exit status 2, nothing on stdout (also with ``--json``), no traceback, and exactly
one line per problem on stderr, ``error: FILE:LINE: KEY: message`` (the contract's "one-line
message that names the file, line and key").  The broken specs are derived from the shipped
``inteco_mls.yaml`` (without its designs) by text replacement, so they stay realistic.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import EI, INTECO, line_of, run_cli, without_designs

LINE = re.compile(r"^error: (?P<file>.+?):(?P<line>\d+): (?:(?P<key>[\w.]+): )?(?P<msg>.+)$")


@pytest.fixture(scope="module")
def base() -> str:
    return without_designs(INTECO.read_text(encoding="utf-8"))


def replace(text: str, old: str, new: str) -> str:
    assert old in text, f"{old!r} is not in the shipped spec any more"
    return text.replace(old, new, 1)


def check_failure(
    args, expected: list[tuple[int | None, str, str]], file: str, *, extra_lines: int = 0
):
    """Run ``maglev ARGS`` (human and --json) and compare stderr with ``(line, key, message part)``."""
    for json_flag in ((), ("--json",)) if args[0] == "design" else ((),):
        code, out, err = run_cli(*args, *json_flag)
        assert code == 2, (code, err)
        assert out == "", out
        assert "Traceback" not in err
        lines = [x for x in err.splitlines() if x.strip()]
        assert len(lines) == len(expected) + extra_lines, err
        remaining = lines[: len(expected)]
        for line, key, message in expected:
            match = [x for x in remaining if _matches(x, file, line, key, message)]
            assert match, f"no line for {file}:{line}: {key}: ...{message}... in\n{err}"
            remaining.remove(match[0])


def _matches(text: str, file: str, line: int | None, key: str, message: str) -> bool:
    if line is None:
        return text.startswith(f"error: {file}: ") and message in text
    m = LINE.match(text)
    return bool(
        m
        and m["file"] == file
        and int(m["line"]) == line
        and (m["key"] or "") == key
        and message in m["msg"]
    )


def write(tmp_path: Path, text: str | bytes, name: str = "broken.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# -- the file itself ---------------------------------------------------------------------------------
def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    check_failure(("design", path), [(None, "", "no such file")], str(path))


def test_directory(tmp_path):
    check_failure(("design", tmp_path), [(None, "", "is a directory")], str(tmp_path))


def test_not_utf8(tmp_path, base):
    lines = base.encode().split(b"\n")
    lines[5] = lines[5] + b" \xff\xfe"
    path = write(tmp_path, b"\n".join(lines))
    check_failure(("design", path), [(6, "", "not UTF-8 text")], str(path))


def test_nul_character(tmp_path, base):
    text = replace(base, "description: ball mass", "description: ball\x00mass")
    path = write(tmp_path, text)
    check_failure(("design", path), [(line_of(text, "ball\x00mass"), "", "not allowed")], str(path))


def test_yaml_syntax_error(tmp_path, base):
    text = replace(base, "name: inteco_mls", "name: inteco: mls")
    path = write(tmp_path, text)
    check_failure(
        ("design", path), [(line_of(text, "name: inteco: mls"), "", "not valid YAML")], str(path)
    )


def test_yaml_unclosed_brace_names_both_lines(tmp_path, base):
    text = replace(base, "description: ball mass}", "description: ball mass")
    path = write(tmp_path, text)
    code, out, err = run_cli("design", path)
    start = line_of(text, "description: ball mass")
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert f"at line {start})" in err


@pytest.mark.parametrize(
    "tag", ['!!python/object/apply:os.system ["echo hi"]', "!!python/name:os.system"]
)
def test_python_tags_refused(tmp_path, base, tag):
    text = replace(
        base, "description: INTECO MLS steel ball", f"description: {tag}\nx_description: INTECO"
    )
    path = write(tmp_path, text)
    check_failure(("design", path), [(line_of(text, tag), "", "tag not allowed")], str(path))


def test_empty_file(tmp_path):
    path = write(tmp_path, "")
    check_failure(("design", path), [(1, "", "empty")], str(path))
    path = write(tmp_path, "# only a comment\n", "comment.yaml")
    check_failure(("design", path), [(1, "", "empty")], str(path))


def test_top_level_list(tmp_path):
    path = write(tmp_path, "- m: 1\n- g: 2\n")
    check_failure(("design", path), [(1, "", "expected a mapping at the top level")], str(path))


def test_duplicate_keys(tmp_path, base):
    text = replace(base, "  x10:", "  m: 1 kg\n  x10:")
    path = write(tmp_path, text)
    check_failure(
        ("design", path), [(line_of(text, "  m: 1 kg"), "parameters.m", "duplicate key")], str(path)
    )


# -- the content ---------------------------------------------------------------------------------------
CONTENT_CASES = {
    "unknown top-level key": (
        ("designs: {}", "designs: {}\ncolour: red"),
        "colour: red",
        "colour",
        "unknown key",
    ),
    "unknown key in a parameter": (
        ("description: ball mass}", "description: ball mass, colour: red}"),
        "colour: red",
        "parameters.m.colour",
        "unknown key",
    ),
    "wrong type": (
        ("{value: 0.0448 kg,", "{value: [1, 2],"),
        "[1, 2]",
        "parameters.m.value",
        "expected a number",
    ),
    "unit mismatch": (
        ("{value: 0.0448 kg,", "{value: 8 mm,"),
        "{value: 8 mm,    unit: kg",
        "parameters.m.value",
        "expected a mass",
    ),
    "bad unit": (("unit: kg,", "unit: kilos,"), "kilos", "parameters.m.unit", "unknown unit"),
    "undefined symbol": (
        ("x2: -Fem/m + g", "x2: -Fem/mass + g"),
        "-Fem/mass",
        "model.dynamics.x2",
        "undefined symbol 'mass'",
    ),
    "attribute access": (
        ("    x1: x2\n", "    x1: x2.real\n"),
        "x2.real",
        "model.dynamics.x1",
        "attribute",
    ),
    "subscript": (("    x1: x2\n", "    x1: x2[0]\n"), "x2[0]", "model.dynamics.x1", "subscripts"),
    "lambda": (
        ("    x1: x2\n", "    x1: 'lambda x2: x2'\n"),
        "lambda",
        "model.dynamics.x1",
        "lambda",
    ),
    "string literal": (
        ("    x1: x2\n", "    x1: \"'x2'\"\n"),
        "'x2'",
        "model.dynamics.x1",
        "strings",
    ),
    "__import__": (
        ("    x1: x2\n", "    x1: __import__('os')\n"),
        "__import__",
        "model.dynamics.x1",
        "__import__",
    ),
    "unknown function": (
        ("    x1: x2\n", "    x1: foo(x2)\n"),
        "foo(x2)",
        "model.dynamics.x1",
        "unknown function 'foo'",
    ),
    "unknown name": (
        ("    x1: x2\n", "    x1: x2 + bogus\n"),
        "bogus",
        "model.dynamics.x1",
        "undefined symbol 'bogus'",
    ),
    "caret": (
        ("    x1: x2\n", "    x1: x2^2\n"),
        "x2^2",
        "model.dynamics.x1",
        "'^' is not a power",
    ),
    "missing derivative": (
        ("    x1: x2\n", ""),
        "  dynamics:",
        "model.dynamics",
        "missing the derivative of state 'x1'",
    ),
    "huge integer": (
        ("{value: 0.0448 kg,", "{value: " + "9" * 400 + ","),
        "9999",
        "parameters.m.value",
        "too large",
    ),
    "fix unknown signal": (
        ("fix: {x1: x10, x2: 0}", "fix: {x1: x10, x2: 0, x9: 1}"),
        "x9: 1",
        "operating_point.fix.x9",
        "not a state or input",
    ),
}


@pytest.mark.parametrize("case", list(CONTENT_CASES))
def test_content_error(tmp_path, base, case):
    (old, new), needle, key, message = CONTENT_CASES[case]
    text = replace(base, old, new)
    path = write(tmp_path, text)
    check_failure(("design", path), [(line_of(text, needle), key, message)], str(path))


# -- the model: valid spec, impossible plant -----------------------------------------------------------------
def test_no_equilibrium_fixed_velocity(tmp_path, base):
    text = replace(base, "fix: {x1: x10, x2: 0}", "fix: {x1: x10, x2: 1}")
    path = write(tmp_path, text)
    line = line_of(text, "    x1: x2", start=line_of(text, "  dynamics:"))
    check_failure(
        ("design", path), [(line, "model.dynamics.x1", "no equilibrium: dx1/dt = 1")], str(path)
    )


def test_no_equilibrium_inside_bounds(tmp_path, base):
    text = replace(
        base, "description: coil current, min: x3MIN}", "description: coil current, min: 5}"
    )
    path = write(tmp_path, text)
    check_failure(
        ("design", path),
        [
            (
                line_of(text, "solve: [x3, u]"),
                "operating_point.solve",
                "no equilibrium inside the bounds",
            )
        ],
        str(path),
    )


def test_degenerate_input_does_not_act(tmp_path, base):
    # u no longer enters x3' (B = 0); the equilibrium exists: u fixed, x1 and x3 solved
    text = replace(base, "    x3: (ki*u + ci - x3)/fi", "    x3: (ki*0.15 + ci - x3)/fi")
    text = replace(
        text, "fix: {x1: x10, x2: 0}\n  solve: [x3, u]", "fix: {x2: 0, u: 0.15}\n  solve: [x1, x3]"
    )
    path = write(tmp_path, text)
    check_failure(
        ("design", path), [(line_of(text, "  dynamics:"), "model.dynamics", "B = 0")], str(path)
    )


def test_bound_that_cannot_be_evaluated(tmp_path, base):
    text = replace(base, "min: x3MIN}", "min: log(x3MIN)}")
    path = write(tmp_path, text)
    check_failure(
        ("design", path),
        [(line_of(text, "log(x3MIN)"), "model.states.x3.min", "cannot evaluate")],
        str(path),
    )


def test_division_by_zero_in_the_model(tmp_path, base):
    text = replace(base, "{value: 0.0448 kg,", "{value: 0 kg,")
    path = write(tmp_path, text)
    check_failure(
        ("design", path),
        [(line_of(text, "x2: -Fem/m + g"), "model.dynamics.x2", "not finite")],
        str(path),
    )


# -- options -------------------------------------------------------------------------------------------------
def test_unknown_set_name_suggests(tmp_path, base):
    path = write(tmp_path, base)
    for json_flag in ((), ("--json",)):
        code, out, err = run_cli("design", path, "--set", "x11=6mm", *json_flag)
        assert code == 2 and out == "" and "Traceback" not in err
        assert err.splitlines() == [
            f"error: --set x11: no parameter 'x11' in {path}; did you mean x10?"
        ]
    code, out, err = run_cli("design", path, "--set", "Femp=1")
    assert code == 2 and "did you mean" in err and "Femp1" in err and "Femp2" in err


@pytest.mark.parametrize(
    "item, message",
    [
        ("x10", "expected NAME=VALUE"),
        ("=6mm", "expected NAME=VALUE"),
        ("x10=", "expected NAME=VALUE"),
        ("x10={a: 1}", "must be a number"),
        ("x10=[1, 2", "not a number, quantity or list"),
        ("model.nope.x=1", "model.nope does not exist"),
        ("operating_point.fix.x1.deep=1", "cannot set"),
        ("nosection.x=1", "is not a spec section"),
    ],
)
def test_malformed_set(tmp_path, base, item, message):
    path = write(tmp_path, base)
    for json_flag in ((), ("--json",)):
        code, out, err = run_cli("design", path, "--set", item, *json_flag)
        assert code == 2 and out == "" and "Traceback" not in err
        assert len(err.splitlines()) == 1 and err.startswith("error: --set ") and message in err, (
            err
        )


def test_set_value_of_the_wrong_dimension(tmp_path, base):
    path = write(tmp_path, base)
    check_failure(
        ("design", path, "--set", "x10=6 kg"),
        [(line_of(base, "  x10:"), "parameters.x10.value", "expected a length")],
        str(path),
    )


def test_unknown_design_option(tmp_path, base):
    path = write(tmp_path, base)
    code, out, err = run_cli("design", path, "--design", "nope")
    assert code == 2 and out == "" and err.startswith("error: --design nope: no such design")


# -- several problems in one run ---------------------------------------------------------------------------
def test_all_problems_reported_in_one_run(tmp_path, base):
    text = replace(base, "description: ball mass}", "description: ball mass, colour: red}")
    text = replace(text, "{value: 9.78,", "{value: 9.78 mm,")
    text = replace(text, "    x1: x2\n", "    x1: x2.real\n")
    text = replace(text, "    x3: (ki*u + ci - x3)/fi", "    x3: (ki*u + ci - x3)/phi")
    text = replace(text, "designs: {}", "designs: {}\nextra: 1")
    text = replace(text, "  x10:", "  ci: 1 A\n  x10:")
    path = write(tmp_path, text)
    expected = [
        (line_of(text, "colour: red"), "parameters.m.colour", "unknown key"),
        (line_of(text, "9.78 mm"), "parameters.g.value", "expected an acceleration"),
        (line_of(text, "x2.real"), "model.dynamics.x1", "attribute access"),
        (line_of(text, "/phi"), "model.dynamics.x3", "undefined symbol 'phi'"),
        (line_of(text, "extra: 1"), "extra", "unknown key"),
        (line_of(text, "ci: 1 A"), "parameters.ci", "duplicate key"),
    ]
    assert len({line for line, _, _ in expected}) == len(expected)
    check_failure(("design", path), expected, str(path))
    check_failure(("validate", path), expected, str(path), extra_lines=1)  # + "FILE: invalid"


# -- maglev validate -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("spec", [INTECO, EI], ids=["inteco", "ei"])
def test_validate_good_specs(spec):
    code, out, err = run_cli("validate", spec)
    assert code == 0, err
    assert out.startswith(f"{spec}: ok: ") and err == ""


def test_validate_bad_spec(tmp_path, base):
    text = replace(base, "x2: -Fem/m + g", "x2: -Fem/mass + g")
    path = write(tmp_path, text)
    code, out, err = run_cli("validate", path)
    assert code == 2 and out == ""
    assert err.splitlines() == [
        f"error: {path}:{line_of(text, '-Fem/mass')}: model.dynamics.x2: undefined symbol 'mass'",
        f"{path}: invalid",
    ]
    code, out, err = run_cli("validate", path, "--set", "nope=1")
    assert code == 2 and out == "" and "no parameter 'nope'" in err


# -- regressions of fixed bugs ----------------------------------------------------------------------------
def test_power_too_large_in_the_model(tmp_path, base):
    # the exact sympy power used to escape as an ExpressionError without file, line or key
    text = replace(base, "    x1: x2\n", "    x1: x2 + 10**10**10\n")
    path = write(tmp_path, text)
    check_failure(
        ("design", path),
        [(line_of(text, "10**10**10"), "model.dynamics.x1", "too large")],
        str(path),
    )


def test_equilibrium_not_determined(tmp_path, base):
    # used to be printed without file and line
    text = replace(base, "    x3: (ki*u + ci - x3)/fi", "    x3: 0*u")
    path = write(tmp_path, text)
    check_failure(
        ("design", path),
        [(line_of(text, "solve: [x3, u]"), "operating_point.solve", "does not determine u")],
        str(path),
    )


def test_complex_residual_is_called_not_real(tmp_path, base):
    # sqrt of a negative number at the fixed point used to print "dx1/dt = 0 ..., not 0"
    text = replace(base, "    x1: x2\n", "    x1: x2 + sqrt(x1 - 1)\n")
    path = write(tmp_path, text)
    check_failure(
        ("design", path),
        [(line_of(text, "sqrt(x1 - 1)"), "model.dynamics.x1", "(not real)")],
        str(path),
    )


def test_design_kind_that_is_a_list(tmp_path, base):
    # a list as the kind used to crash the validator (unhashable) with a traceback
    text = replace(base, "designs: {}", "designs:\n  pd: {kind: pd, overshoot: 20 %}")
    path = write(tmp_path, text)
    check_failure(
        ("validate", path, "--set", "designs.pd.kind=[1, 2]"),
        [(line_of(text, "  pd: {kind"), "designs.pd.kind", "unknown design kind")],
        str(path),
        extra_lines=1,
    )
