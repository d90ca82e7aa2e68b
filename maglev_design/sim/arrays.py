"""Checked expression trees evaluated on numpy arrays: one call evaluates a whole batch of points.

The sweep evaluates ``f``, the Jacobian entries, the derived constants and the bounds of a model
at thousands of parameter points.  ``sympy.lambdify`` of the symbolic model did that, but building
the model and importing sympy cost more CPU than a whole warm design (0.8 s of a 10^4-point
sweep, issue 17).  The model's numeric plan (:mod:`maglev_design.model.plan`) already holds ``f``
and the Jacobian as strings for the restricted parser; this module turns such a tree (or any
spec :class:`~maglev_design.spec.expr.Expression`) into a closure over numpy ufuncs.  Nothing is
``eval``'d: each node is a whitelisted operation of :mod:`maglev_design.spec.expr`.

Semantics are numpy's, as lambdify's were: ``sqrt`` of a negative number or ``1/0`` give NaN or
inf (the callers mask invalid points) instead of the scalar evaluator's errors.
``tests/test_sweep_plan.py`` checks the closures against ``sympy.lambdify`` of the same models.

One point at a time (the simulator's right-hand side, called four times per RK4 step) a closure
per node costs four times what ``lambdify(..., "math")`` did, so :func:`scalar_source` writes a
tree as Python source instead, the way lambdify does, but from generated tokens only: each name
becomes a generated variable or the value of a constant, each number its ``repr``, each function
one of :data:`SCALAR_NAMESPACE`; no spec text reaches the source, and :func:`compile_source`
runs it with nothing else in scope (``tests/test_sim_numeric_rhs.py`` checks it against
lambdify).

Only numpy and the standard library are imported.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from maglev_design.errors import ExpressionError
from maglev_design.spec.expr import Expression

#: the spec parser's functions as numpy ufuncs (also the reference signals' evaluator)
NUMPY_FUNCTIONS = {
    "abs": np.abs,
    "cos": np.cos,
    "exp": np.exp,
    "log": np.log,
    "sin": np.sin,
    "sqrt": np.sqrt,
    "tan": np.tan,
    "tanh": np.tanh,
}
_FOLDS = {"min": np.minimum, "max": np.maximum}
_OPS = {
    "add": operator.add,
    "sub": operator.sub,
    "mul": operator.mul,
    "div": operator.truediv,
}

Env = Mapping[str, object]


def _pow(a, b):
    if type(a) is int and type(b) is int:  # two literals (2**-1): a float, never an exact int
        return float(a) ** b
    return a**b


def compile_tree(tree: tuple) -> Callable[[Env], object]:
    """A function of ``env`` (name -> number or array) computing the checked ``tree``.

    Examples
    --------
    >>> from maglev_design.spec.expr import parse_expression
    >>> fn = compile_tree(parse_expression("k*u**2 - max(x, 0)").tree)
    >>> fn({"k": 2.0, "u": np.array([1.0, 3.0]), "x": np.array([-1.0, 1.0])}).tolist()
    [2.0, 17.0]
    """
    kind = tree[0]
    if kind == "num":
        value = tree[1] if type(tree[1]) is int else np.float64(tree[1])
        return lambda env: value
    if kind == "pi":
        return lambda env: math.pi
    if kind == "name":
        name = tree[1]
        return lambda env: env[name]
    if kind == "neg":
        inner = compile_tree(tree[1])
        return lambda env: -inner(env)
    if kind == "call":
        args = [compile_tree(a) for a in tree[2]]
        if tree[1] in _FOLDS:
            fold = _FOLDS[tree[1]]

            def folded(env):
                out = args[0](env)
                for a in args[1:]:
                    out = fold(out, a(env))
                return out

            return folded
        fn, arg = NUMPY_FUNCTIONS[tree[1]], args[0]
        return lambda env: fn(arg(env))
    return _compile_ops(tree)


def _compile_ops(tree: tuple) -> Callable[[Env], object]:
    """A left-associative chain ``("ops", first, ((op, operand), ...))``, folded left to right
    (the order Python evaluates ``a*b/c``, so the rounding is that of the printed formula)."""
    first = compile_tree(tree[1])
    rest = [(_OPS.get(op, _pow), compile_tree(sub)) for op, sub in tree[2]]

    def chain(env):
        out = first(env)
        for op, fn in rest:
            out = op(out, fn(env))
        return out

    return chain


def compile_expression(expr: Expression) -> Callable[[Env], object]:
    """:func:`compile_tree` of a parsed spec expression."""
    return compile_tree(expr.tree)


def positional(trees: Sequence[tuple], names: Sequence[str]) -> Callable[..., list]:
    """``fn(*values)`` -> the list of every tree's value, with ``values`` in the order of ``names``
    (the calling convention of ``sympy.lambdify(names, [exprs...])``)."""
    fns = [compile_tree(t) for t in trees]
    order = tuple(names)

    def call(*values):
        env = dict(zip(order, values, strict=True))
        return [fn(env) for fn in fns]

    return call


def needed_expressions(model, symbols: set[str]) -> list[tuple[str, tuple]]:
    """The model's named expressions that formulas using ``symbols`` need (directly or through
    one another), as ``(name, tree)`` in the model's order (each uses only earlier ones)."""
    wanted = set(symbols)
    keep = []
    for name, expr in reversed(model.expressions):
        if name in wanted:
            keep.append((name, expr.tree))
            wanted |= expr.symbols
    return keep[::-1]


def model_outputs(model, names: Sequence[str]) -> Callable[..., list]:
    """``fn(*values)`` -> every output ``h`` of a spec's nonlinear model on numpy arrays, from the
    spec's own trees (the named expressions it uses evaluated first), with ``values`` in the
    order of ``names`` (states, inputs, constants): what ``sympy.lambdify`` of the symbolic
    model's ``h`` computes, without sympy."""
    used = {s for o in model.outputs for s in o.equation.symbols}
    steps = [(n, compile_tree(t)) for n, t in needed_expressions(model, used)]
    fns = [compile_tree(o.equation.tree) for o in model.outputs]
    order = tuple(names)

    def call(*values):
        env = dict(zip(order, values, strict=True))
        for name, fn in steps:
            env[name] = fn(env)
        return [fn(env) for fn in fns]

    return call


# -- scalars: one point, python floats, the parameters folded in ----------------------------------
#: what :func:`scalar_source` raises when a subtree of constants alone has no finite value
#: (``1/0``, ``sqrt(-1)``, an overflow): the caller takes another route
UNFOLDABLE = (ArithmeticError, ValueError, TypeError)


def pow_scalar(a, b):
    """``a**b`` of python numbers; a negative base to a fractional power (Python: a complex
    number) raises :class:`~maglev_design.errors.ExpressionError` (a ``ValueError``, as
    ``math.pow`` raises)."""
    out = float(a) ** b if type(a) is int and type(b) is int else a**b
    if type(out) is complex:
        raise ExpressionError("math domain error (a negative number to a fractional power)")
    return out


#: the runtime names of the functions the generated source may call (nothing else is in scope)
SCALAR_NAMESPACE = {
    "_abs": abs, "_cos": math.cos, "_exp": math.exp, "_log": math.log, "_sin": math.sin,
    "_sqrt": math.sqrt, "_tan": math.tan, "_tanh": math.tanh, "_min": min, "_max": max,
    "_pow": pow_scalar,
}  # fmt: skip
_SCALAR_FUNCS = {name[1:]: fn for name, fn in SCALAR_NAMESPACE.items() if name != "_pow"}
_SCALAR_OPS = {**_OPS, "pow": pow_scalar}
_SYMBOLS = {"add": "+", "sub": "-", "mul": "*", "div": "/"}


def literal(value) -> str:
    """Python source of a number (``repr`` round-trips a float exactly); a non-finite one has no
    literal and raises :class:`~maglev_design.errors.ExpressionError` (a ``ValueError``)."""
    if type(value) is int:
        return repr(value)
    value = float(value)
    if not math.isfinite(value):
        raise ExpressionError(f"{value!r} has no literal")
    return repr(value)


def scalar_source(tree: tuple, names: Mapping[str, str], constants: Mapping[str, float]):
    """Python source of ``tree`` on python floats, or its value when it depends on ``constants``
    alone (a float, or an int literal).

    The simulator's right-hand side is one generated function of the model's formulas (as
    ``sympy.lambdify(..., "math")`` makes one), so that a simulation needs no sympy and a step
    costs what lambdify's did (a closure per node costs four times as much).  No spec text
    reaches the source: a name becomes the generated variable ``names[name]`` or the value of a
    constant, a number its ``repr``, a function one of :data:`SCALAR_NAMESPACE`; every node is
    parenthesised, and the leading constant operands of a chain are folded left to right (the
    rounding of the printed formula).  Semantics are :mod:`math`'s, as lambdify's ``"math"``
    module: ``sqrt``/``log`` of a negative number raise ``ValueError``, ``exp`` overflow
    ``OverflowError``.  Raises one of :data:`UNFOLDABLE` when a constant subtree has no finite
    value.

    Examples
    --------
    >>> from maglev_design.spec.expr import parse_expression
    >>> scalar_source(parse_expression("k*2*u**2 - max(x, 0)").tree, {"u": "z0", "x": "z1"}, {"k": 1.5})
    '((3.0 * (z0 ** 2)) - _max(z1, 0))'
    >>> scalar_source(parse_expression("sqrt(k) + 1").tree, {}, {"k": 4.0})
    3.0
    """
    out = _source(tree, names, constants)
    if not isinstance(out, str):
        literal(out)  # a non-finite value has no literal
    return out


def _source(tree: tuple, names: Mapping[str, str], consts: Mapping[str, float]):
    kind = tree[0]
    if kind == "num":
        return tree[1] if type(tree[1]) is int else float(tree[1])
    if kind == "pi":
        return math.pi
    if kind == "name":
        return consts[tree[1]] if tree[1] in consts else names[tree[1]]
    if kind == "neg":
        inner = _source(tree[1], names, consts)
        return f"(-{inner})" if isinstance(inner, str) else -inner
    if kind == "call":
        args = [_source(a, names, consts) for a in tree[2]]
        if not any(isinstance(a, str) for a in args):
            return _SCALAR_FUNCS[tree[1]](*args)
        return f"_{tree[1]}({', '.join(_text(a) for a in args)})"
    acc = _source(tree[1], names, consts)
    for op, sub in tree[2]:
        rhs = _source(sub, names, consts)
        if not isinstance(acc, str) and not isinstance(rhs, str):
            acc = _SCALAR_OPS[op](acc, rhs)
        elif op == "pow":
            if type(rhs) is int:  # a float to an integer power: always real
                acc = f"({_text(acc)} ** {rhs})"
            else:
                acc = f"_pow({_text(acc)}, {_text(rhs)})"
        else:
            acc = f"({_text(acc)} {_SYMBOLS[op]} {_text(rhs)})"
    return acc


def _text(value) -> str:
    if isinstance(value, str):
        return value
    text = literal(value)
    return f"({text})" if text.startswith("-") else text


def compile_source(source: str, names: Sequence[str]) -> list[Callable]:
    """The functions ``names`` defined by generated ``source`` (:func:`scalar_source` and plain
    arithmetic on generated names only), with nothing but :data:`SCALAR_NAMESPACE` in scope."""
    scope = {"__builtins__": {}, **SCALAR_NAMESPACE}
    exec(compile(source, f"<maglev {names[0]}>", "exec"), scope)  # generated: no spec text
    return [scope[name] for name in names]
