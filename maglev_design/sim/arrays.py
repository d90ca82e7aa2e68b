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

Only numpy and the standard library are imported.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from maglev_design.spec.expr import Expression

_FUNCTIONS = {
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
        fn, arg = _FUNCTIONS[tree[1]], args[0]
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
