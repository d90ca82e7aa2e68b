"""The spec's nonlinear model as sympy expressions: ``x' = f(x, u)``, ``y = h(x, u)``.

Parameters stay symbolic here so the Jacobian entries can be shown in closed form
(``a21 = x3**2*FemP1*exp(-x1/FemP2)/(m*FemP2**2)``); numbers are substituted later.
"""

from __future__ import annotations

from dataclasses import dataclass

from maglev_design.errors import ExpressionError, ModelError
from maglev_design.spec.schema import NonlinearModel


@dataclass(frozen=True)
class SymbolicModel:
    """sympy symbols and expressions of a nonlinear model (parameters symbolic)."""

    states: tuple  # sympy Symbols, in spec order
    inputs: tuple
    parameters: dict  # name -> Symbol (parameters and derived constants)
    f: tuple  # derivative of each state
    h: tuple  # each output

    @property
    def signals(self) -> dict:
        return {str(s): s for s in self.states + self.inputs}


def symbolic_model(model: NonlinearModel, constant_names) -> SymbolicModel:
    """Build sympy expressions of ``f`` and ``h`` with the auxiliary expressions expanded in place.

    Examples
    --------
    >>> from maglev_design.spec.expr import parse_expression as P
    >>> from maglev_design.spec.schema import NonlinearModel, Signal
    >>> m = NonlinearModel((Signal("x"),), (Signal("u"),), (Signal("y", equation=P("x")),),
    ...                    (("F", P("k*u**2")),), (("x", P("F - x")),))
    >>> symbolic_model(m, ["k"]).f
    (k*u**2 - x,)
    """
    import sympy

    table = {name: sympy.Symbol(name, real=True) for name in constant_names}
    parameters = dict(table)
    states = tuple(sympy.Symbol(s.name, real=True) for s in model.states)
    inputs = tuple(sympy.Symbol(s.name, real=True) for s in model.inputs)
    table.update({str(s): s for s in states + inputs})

    def convert(expr, key: str):
        try:
            return expr.to_sympy(table)
        except ExpressionError as exc:  # e.g. an exact power too large to compute
            raise ModelError(str(exc), key=key) from None

    for name, expr in model.expressions:
        table[name] = convert(expr, f"model.expressions.{name}")
    f = tuple(
        convert(dict(model.dynamics)[s.name], f"model.dynamics.{s.name}") for s in model.states
    )
    h = tuple(convert(o.equation, f"model.outputs.{o.name}") for o in model.outputs)
    return SymbolicModel(states, inputs, parameters, f, h)
