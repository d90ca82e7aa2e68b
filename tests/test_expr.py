"""Tests for maglev_design.spec.expr: the restricted math-expression parser."""

from __future__ import annotations

import math

import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from maglev_design.errors import ExpressionError
from maglev_design.spec.expr import (
    FUNCTIONS,
    MAX_LENGTH,
    Expression,
    check_symbols,
    parse_expression,
)

SPEC_EXAMPLES = [
    ("(ki*u + ci - x3)/fi", {"ki", "u", "ci", "x3", "fi"}),
    ("x3**2*(FemP1/FemP2)*exp(-x1/FemP2)", {"x3", "FemP1", "FemP2", "x1"}),
    ("-sqrt(30/M)*1.201", {"M"}),
    ("N**2*mu0*A/4", {"N", "mu0", "A"}),
    ("tau*194690*H0", {"tau", "H0"}),
    ("2*pi*e", {"e"}),  # pi is a constant, e is an ordinary name
    ("min(a, b, c) + max(1, x)", {"a", "b", "c", "x"}),
    ("abs(sin(t)) + cos(t) + tan(t) + tanh(t) + log(q)", {"t", "q"}),
    ("+x", {"x"}),
    ("-(-x)", {"x"}),
    ("1e-3*m_1", {"m_1"}),
    ("  x + 1  ", {"x"}),
    ("(a\n + b)", {"a", "b"}),
    ("a\n+ b", {"a", "b"}),  # newlines (YAML block scalars) are spaces
    ("3", set()),
    ("pi", set()),
]


@pytest.mark.parametrize(("text", "symbols"), SPEC_EXAMPLES)
def test_parse_good(text, symbols):
    expr = parse_expression(text)
    assert isinstance(expr, Expression)
    assert expr.symbols == frozenset(symbols)
    assert expr.text == text.strip()
    assert str(expr) == text.strip()


def test_spec_examples_evaluate():
    v = {"ki": 2.0, "u": 3.0, "ci": 1.0, "x3": 4.0, "fi": 0.5}
    assert parse_expression("(ki*u + ci - x3)/fi").evaluate(v) == pytest.approx(6.0)
    v = {"x3": 1.5, "FemP1": 2.0, "FemP2": 0.5, "x1": 0.1}
    got = parse_expression("x3**2*(FemP1/FemP2)*exp(-x1/FemP2)").evaluate(v)
    assert got == pytest.approx(1.5**2 * 4 * math.exp(-0.2))
    assert parse_expression("-sqrt(30/M)*1.201").evaluate({"M": 0.0448}) == pytest.approx(
        -math.sqrt(30 / 0.0448) * 1.201
    )
    v = {"N": 100, "mu0": 4e-7 * math.pi, "A": 1e-4}
    assert parse_expression("N**2*mu0*A/4").evaluate(v) == pytest.approx(
        1e4 * 4e-7 * math.pi * 1e-4 / 4
    )
    assert parse_expression("tau*194690*H0").evaluate({"tau": 2, "H0": 0.5}) == 194690.0
    assert parse_expression("2*pi*e").evaluate({"e": 1.0}) == pytest.approx(2 * math.pi)
    assert parse_expression("min(3, 1, 2) + max(1, 5)").evaluate({}) == 6.0
    assert parse_expression("abs(-2)").evaluate({}) == 2.0


def test_numbers_become_constant_expressions():
    for value in (3, 2.5, -1, 0, 1e-9):
        expr = parse_expression(value)
        assert expr.symbols == frozenset()
        assert expr.evaluate({}) == value
    assert parse_expression(3).text == "3"
    assert parse_expression(2).to_sympy({}) == sympy.Integer(2)
    assert parse_expression(0.5).to_sympy({}) == sympy.Float(0.5)


def test_expressions_compare_by_text_and_are_frozen():
    assert parse_expression("a+b") == parse_expression(" a+b ")
    assert parse_expression("a+b") != parse_expression("b+a")
    with pytest.raises(AttributeError):
        parse_expression("a").text = "b"  # type: ignore[misc]
    assert hash(parse_expression("a*b")) == hash(parse_expression("a*b"))


def test_long_sums_are_not_too_deep():
    text = "+".join(["x"] * 999)
    assert len(text) <= MAX_LENGTH
    expr = parse_expression(text)
    assert expr.evaluate({"x": 1.0}) == 999.0
    assert expr.to_sympy({"x": sympy.Symbol("x")}) == 999 * sympy.Symbol("x")


def test_operator_semantics_follow_python():
    ev = lambda t, **v: parse_expression(t).evaluate(v)  # noqa: E731
    assert ev("a - b - c", a=1, b=2, c=3) == -4.0
    assert ev("a / b / c", a=12, b=2, c=3) == 2.0
    assert ev("a ** b ** c", a=2, b=3, c=2) == 512.0
    assert ev("(a ** b) ** c", a=2, b=3, c=2) == 64.0
    assert ev("-2**2") == -4.0
    assert ev("2*3 + 4*5 - 6/3") == 24.0
    assert ev("7/2") == 3.5  # true division


# ------------------------------------------------------------------------------- rejected

BAD = [
    ("x.real", "attribute access is not allowed"),
    ("math.exp(x)", "attribute access is not allowed"),
    ("().__class__", "attribute access is not allowed"),
    ("x[0]", "subscripts"),
    ("lambda: 1", "lambda is not allowed"),
    ("'abc'", "strings are not allowed"),
    ("b'abc'", "bytes are not allowed"),
    ("1j", "complex numbers are not allowed"),
    ("True", "booleans are not allowed"),
    ("None", "'None' is not allowed"),
    ("...", "'Ellipsis' is not allowed"),
    ("a < b", "comparisons are not allowed"),
    ("a == b", "comparisons are not allowed"),
    ("a and b", "'and'/'or' are not allowed"),
    ("a or b", "'and'/'or' are not allowed"),
    ("not a", "'not' is not allowed"),
    ("~a", "'~' is not allowed"),
    ("a if b else c", "conditional expressions"),
    ("[x for x in y]", "comprehensions are not allowed"),
    ("(x for x in y)", "comprehensions are not allowed"),
    ("{x for x in y}", "comprehensions are not allowed"),
    ("{x: 1 for x in y}", "comprehensions are not allowed"),
    ("f'{x}'", "f-strings are not allowed"),
    ("exp(*a)", "'*' unpacking is not allowed"),
    ("exp(x=1)", "keyword arguments are not allowed"),
    ("exp(**a)", "keyword arguments are not allowed"),
    ("__import__('os')", "name '__import__' is not allowed"),
    ("__builtins__", "name '__builtins__' is not allowed"),
    ("x + __x__", "dunder"),
    (
        "foo(x)",
        "unknown function 'foo'; allowed: abs, cos, exp, log, max, min, sin, sqrt, tan, tanh",
    ),
    ("eval('1')", "unknown function 'eval'"),
    ("x(1)", "unknown function 'x'"),
    ("exp(x)(1)", "only calls of named functions are allowed"),
    ("(1)(2)", "only calls of named functions are allowed"),
    ("a ^ 2", "'^' is not a power; use **"),
    ("a // 2", "'//' (floor division) is not allowed"),
    ("a % 2", "'%' (modulo) is not allowed"),
    ("a @ b", "'@' (matrix product) is not allowed"),
    ("a << 1", "bit operator '<<' is not allowed"),
    ("a >> 1", "bit operator '>>' is not allowed"),
    ("a | b", "bit operator '|' is not allowed"),
    ("a & b", "bit operator '&' is not allowed"),
    ("(a := 1)", "':=' is not allowed"),
    ("1, 2", "a tuple"),
    ("[1, 2]", "lists are not allowed"),
    ("{1, 2}", "sets are not allowed"),
    ("{1: 2}", "dicts are not allowed"),
    ("exp", "'exp' is a function; call it as exp(...)"),
    ("exp(1, 2)", "exp() takes 1 argument, got 2"),
    ("sin()", "sin() takes 1 argument, got 0"),
    ("min(1)", "min() takes at least 2 arguments, got 1"),
    ("max()", "max() takes at least 2 arguments, got 0"),
    ("1e999", "not finite"),
    ("a +* b", "syntax error at column 4"),
    ("1 2", "syntax error at column 3"),
    ("(a + b", "syntax error"),
    ("x if", "syntax error"),
    ("*a", "syntax error"),
    ("", "empty expression"),
    ("   \n ", "empty expression"),
    (
        "x" * (MAX_LENGTH + 1),
        f"expression too long ({MAX_LENGTH + 1} characters; at most {MAX_LENGTH})",
    ),
    ("-" * 500 + "1", "nested too deeply"),
    ("2**" * 150 + "2", "nested too deeply"),
    ("(" * 250 + "1" + ")" * 250, "too many nested parentheses"),
    ("a # comment", "character '#' at column 3 is not allowed"),
    ("a; b", "character ';'"),
    ("a \\\n+ b", "character '\\\\'"),
    ("a\0", "character '\\x00'"),
    ("2 \u2212 3", "character '\u2212' at column 3 is not allowed"),
    ("2·x", "expressions are ASCII"),
    ("µ0*x", "expressions are ASCII"),
    (True, "got a boolean"),
    (None, "expected a math expression, got NoneType"),
    ([1], "expected a math expression, got list"),
    (math.inf, "not finite"),
    (math.nan, "not finite"),
]


@pytest.mark.parametrize(("text", "reason"), BAD)
def test_parse_bad(text, reason):
    with pytest.raises(ExpressionError) as info:
        parse_expression(text)
    message = str(info.value)
    assert reason in message
    assert "\n" not in message


def test_errors_carry_the_column():
    with pytest.raises(ExpressionError, match=r"attribute access is not allowed \(at column 5\)"):
        parse_expression("1 + x.y")


def test_expression_error_is_value_error():
    with pytest.raises(ValueError):
        parse_expression("import os")


# -------------------------------------------------------------------------------- evaluate

EVAL_ERRORS = [
    ("x + 1", {}, "undefined symbol 'x'"),
    ("x", {"x": "abc"}, "value of 'x' is not a number"),
    ("x", {"x": math.inf}, "not finite"),
    ("log(0)", {}, "log() of a non-positive number"),
    ("log(x)", {"x": -1.0}, "log() of a non-positive number"),
    ("sqrt(-1)", {}, "sqrt() of a negative number"),
    ("1/0", {}, "division by zero"),
    ("x/(y - y)", {"x": 1, "y": 2}, "division by zero"),
    ("exp(1000)", {}, "overflow in exp("),
    ("10.0**400", {}, "overflow in 10.0**400.0"),
    ("x*1e300*1e300", {"x": 1.0}, "overflow"),
    ("(-8)**(1/3)", {}, "cannot raise a negative number to a fractional power ((-8.0)**"),
    ("0**-1", {}, "cannot raise zero to a negative power"),
    ("sin(1e308*10)", {}, "overflow"),
    ("1" + "0" * 400, {}, "number too large"),
]


@pytest.mark.parametrize(("text", "values", "reason"), EVAL_ERRORS)
def test_evaluate_errors(text, values, reason):
    expr = parse_expression(text)
    with pytest.raises(ExpressionError) as info:
        expr.evaluate(values)
    assert reason in str(info.value)


def test_evaluate_uses_math_and_returns_float():
    expr = parse_expression("exp(x) + 2")
    result = expr.evaluate({"x": 0})
    assert type(result) is float and result == 3.0
    assert parse_expression("pi").evaluate({}) == math.pi
    assert parse_expression("(-2)**3").evaluate({}) == -8.0
    assert parse_expression("(-2.0)**2.0").evaluate({}) == 4.0


# -------------------------------------------------------------------------------- to_sympy


def test_to_sympy_structure():
    x, y = sympy.symbols("x y")
    expr = parse_expression("x3**2*(FemP1/FemP2)*exp(-x1/FemP2)")
    syms = {name: sympy.Symbol(name) for name in expr.symbols}
    got = expr.to_sympy(syms)
    x3, p1, p2, x1 = (syms[n] for n in ("x3", "FemP1", "FemP2", "x1"))
    assert sympy.simplify(got - x3**2 * p1 / p2 * sympy.exp(-x1 / p2)) == 0
    assert parse_expression("2*x").to_sympy({"x": x}) == 2 * x
    assert parse_expression("x/2").to_sympy({"x": x}) == x / 2  # exact rational 1/2
    assert parse_expression("1/3").to_sympy({}) == sympy.Rational(1, 3)
    assert parse_expression("x**2").to_sympy({"x": x}).exp == sympy.Integer(2)
    assert parse_expression("0.5*x").to_sympy({"x": x}) == sympy.Float(0.5) * x
    assert parse_expression("pi").to_sympy({}) is sympy.pi
    assert parse_expression("abs(x) + min(x, y) + max(x, y)").to_sympy({"x": x, "y": y}) == (
        sympy.Abs(x) + sympy.Min(x, y) + sympy.Max(x, y)
    )
    assert parse_expression("a - b").to_sympy({"a": x, "b": y}) == x - y
    # names may map to expressions or numbers
    assert parse_expression("k*u").to_sympy({"k": 2 * y, "u": 3}) == 6 * y


def test_to_sympy_errors():
    with pytest.raises(ExpressionError, match="undefined symbol 'x'"):
        parse_expression("x + 1").to_sympy({})
    with pytest.raises(ExpressionError, match="mapped to a string"):
        parse_expression("x").to_sympy({"x": "__import__('os')"})
    with pytest.raises(ExpressionError, match="not a sympy object"):
        parse_expression("x").to_sympy({"x": object()})
    with pytest.raises(ExpressionError, match="exact power is too large"):
        parse_expression("10**10**10").to_sympy({})


def test_check_symbols():
    assert check_symbols(parse_expression("a*b + c"), {"a"}) == ["b", "c"]
    assert check_symbols("a*b + exp(pi)", {"a", "b"}) == []
    assert check_symbols(3.0, set()) == []
    with pytest.raises(ExpressionError):
        check_symbols("a ^ b", {"a", "b"})


def test_functions_table():
    assert set(FUNCTIONS) == {
        "exp",
        "log",
        "sqrt",
        "sin",
        "cos",
        "tan",
        "tanh",
        "abs",
        "min",
        "max",
    }


# -------------------------------------------------------------------------- property tests

VALID = [t for t, _ in SPEC_EXAMPLES] + ["min(x, 2) * max(y, z)", "a**-b", "1.5e3*x"]
CHARS = st.sampled_from(list("()+-*/^%.,:=<>!&|@~#;'\"[]{}_ \n\t\\0123456789eExyz"))
NOISE = st.one_of(CHARS, st.sampled_from(["**", "__", "lambda", "if", "exp(", ".real", "'s'"]))


@st.composite
def mutated_expression(draw):
    text = draw(st.sampled_from(VALID))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        if draw(st.booleans()) or not text:
            text = text[:i] + draw(NOISE) + text[i:]
        else:
            text = text[:i] + text[i + 1 :]
    return text


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(max_size=40), st.text(CHARS, max_size=25), mutated_expression()))
def test_property_random_text_only_expression_error(text):
    try:
        expr = parse_expression(text)
    except ExpressionError as exc:
        assert "\n" not in str(exc)
        return
    assert isinstance(expr, Expression)
    try:
        result = expr.evaluate(dict.fromkeys(expr.symbols, 1.5))
    except ExpressionError:
        return
    assert math.isfinite(result)


NAMES = ["x", "y", "z", "mu0"]
UNARY = ["exp", "log", "sqrt", "sin", "cos", "tan", "tanh", "abs"]
leaves = st.one_of(
    st.integers(0, 20).map(str),
    st.sampled_from(["0.5", "1.25", "0.1", "3.7", "2.0", "1e-3"]),
    st.sampled_from(NAMES),
)


def _extend(children):
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", "*", "/"]), children).map(
            lambda t: f"({t[0]} {t[1]} {t[2]})"
        ),
        st.tuples(children, st.sampled_from(["0", "1", "2", "3", "-1", "0.5", "-2"])).map(
            lambda t: f"({t[0]})**{t[1]}"
        ),
        children.map(lambda c: f"(-{c})"),
        st.tuples(st.sampled_from(UNARY), children).map(lambda t: f"{t[0]}({t[1]})"),
        st.tuples(st.sampled_from(["min", "max"]), st.lists(children, min_size=2, max_size=3)).map(
            lambda t: f"{t[0]}({', '.join(t[1])})"
        ),
    )


expressions = st.recursive(leaves, _extend, max_leaves=8)


def _perturbed(tree, factor):
    """The same tree with every non-zero number multiplied by ``factor``."""
    kind = tree[0]
    if kind == "num":
        return ("num", float(tree[1]) * factor) if tree[1] else tree
    if kind == "neg":
        return ("neg", _perturbed(tree[1], factor))
    if kind == "call":
        return ("call", tree[1], tuple(_perturbed(a, factor) for a in tree[2]))
    if kind == "ops":
        return (
            "ops",
            _perturbed(tree[1], factor),
            tuple((op, _perturbed(s, factor)) for op, s in tree[2]),
        )
    return tree


def _well_conditioned(expr, values, result):
    """True when tiny relative changes of every input change the result only a little."""
    for factor in (1 + 1e-10, 1 - 1e-10):
        moved = Expression(expr.text, expr.symbols, _perturbed(expr.tree, factor))
        try:
            other = moved.evaluate({k: v * factor for k, v in values.items()})
        except ExpressionError:
            return False
        if not math.isclose(other, result, rel_tol=1e-6, abs_tol=1e-300):
            return False
    return True


@settings(max_examples=200, deadline=None)
@given(
    text=expressions,
    values=st.fixed_dictionaries(
        {n: st.floats(-3, 3).filter(lambda v: abs(v) > 0.05) for n in NAMES}
    ),
)
def test_property_evaluate_matches_sympy(text, values):
    expr = parse_expression(text)
    assert expr.symbols <= set(NAMES)
    try:
        result = expr.evaluate(values)
    except ExpressionError:
        return
    syms = {n: sympy.Symbol(n) for n in NAMES}
    try:
        sym_expr = expr.to_sympy(syms)
    except ExpressionError:
        return
    exact = sym_expr.evalf(30, subs={syms[n]: sympy.Float(v, 30) for n, v in values.items()})
    try:
        value = complex(exact)
    except (TypeError, ValueError):
        return  # zoo / nan: sympy cannot give a number
    if not (math.isfinite(value.real) and math.isfinite(value.imag)):
        return
    if not _well_conditioned(expr, values, result):
        return
    # absolute floor: a difference that cancels to 0 in floats may be ~1e-165 at 30 digits
    scale = max(abs(result), 1e-300)
    assert abs(value.imag) <= 1e-9 * scale + 1e-12
    assert math.isclose(value.real, result, rel_tol=1e-7, abs_tol=1e-12), (text, values)
