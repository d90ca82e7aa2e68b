"""The spec's nonlinear model as numpy functions, lambdified once, batched over parameter points.

``f(x, u)``, ``h(x)``, ``dh/dt`` and the Jacobians come from the same sympy expressions
:class:`~maglev_design.model.plant.PlantBuilder` linearises (the spec strings went through the
restricted parser; ``sympy.lambdify`` turns those sympy objects, never spec text, into numpy
code).  Every function takes arrays: states ``(n, B)``, inputs ``(m, B)`` and parameter values of
shape ``(B,)`` (or scalars), so one call evaluates ``B`` operating points at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from maglev_design.errors import ModelError
from maglev_design.spec.schema import Spec


def _stack(rows, shape) -> np.ndarray:
    """A list of lambdified results (scalars or arrays) as one float array ``(len(rows), *shape)``."""
    try:
        out = np.array(rows, dtype=float)
        if out.shape[1:] == tuple(shape):
            return out
    except ValueError:
        pass
    return np.stack([np.broadcast_to(np.asarray(r, dtype=float), shape) for r in rows])


class NonlinearPlant:
    """Numeric ``f``, ``h``, output derivative and Jacobians of a spec's nonlinear model.

    Examples
    --------
    >>> from maglev_design.spec.load import load_spec
    >>> plant = NonlinearPlant(load_spec("specs/inteco_mls.yaml"))  # doctest: +SKIP
    >>> plant.f(np.array([[0.008], [0.0], [0.284]]), np.array([[0.154]]), plant.parameters())  # doctest: +SKIP
    """

    def __init__(self, spec: Spec):
        if spec.model is None:
            raise ModelError(
                "simulation needs a nonlinear model (the spec gives a linear plant only)",
                key="model",
            )
        import sympy

        from maglev_design.model.linearize import jacobians
        from maglev_design.model.nonlinear import symbolic_model

        self.spec = spec
        model = spec.model
        self._sympy = sympy
        constants = [p.name for p in spec.parameters] + [d.name for d in spec.derived]
        sym = symbolic_model(model, constants)
        self.states = model.state_names
        self.inputs = model.input_names
        self.outputs = tuple(o.name for o in model.outputs)
        self.parameter_names = tuple(sym.parameters)
        args = [*sym.states, *sym.inputs, *sym.parameters.values()]
        self._f = sympy.lambdify(args, list(sym.f), "numpy")
        self._h = sympy.lambdify(args, list(sym.h), "numpy")
        ydot = [
            sum(
                (sympy.diff(h, x) * fx for x, fx in zip(sym.states, sym.f, strict=True)),
                sympy.Integer(0),
            )
            for h in sym.h
        ]
        self.output_depends_on_input = any(sympy.diff(h, u) != 0 for h in sym.h for u in sym.inputs)
        self.derivative_depends_on_input = any(
            sympy.simplify(sympy.diff(y, u)) != 0 for y in ydot for u in sym.inputs
        )
        self._ydot = sympy.lambdify(args, ydot, "numpy")
        A, B, C, D = jacobians(sym)
        self._jac = [sympy.lambdify(args, list(M), "numpy") for M in (A, B, C, D)]
        self._shapes = [M.shape for M in (A, B, C, D)]
        self.n, self.m, self.p = len(self.states), len(self.inputs), len(self.outputs)
        self._symbolic = (sym, ydot)

    def expressions(self, values: Mapping[str, float]):
        """sympy ``(states, inputs, f, h, dy/dt)`` with the parameter values substituted (one point)."""
        sym, ydot = self._symbolic
        subs = {s: float(values[k]) for k, s in sym.parameters.items()}
        return (
            sym.states,
            sym.inputs,
            [e.subs(subs) for e in sym.f],
            [e.subs(subs) for e in sym.h],
            [e.subs(subs) for e in ydot],
        )

    # -- values ---------------------------------------------------------------------------------
    def parameters(self, values: Mapping[str, object] | None = None) -> list:
        """Parameter arguments in lambdify order from ``values`` (default: the spec's nominal)."""
        vals = values if values is not None else self.spec.values()
        return [vals[k] for k in self.parameter_names]

    def bounds(
        self, values: Mapping[str, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(xmin, xmax, umin, umax)`` at one parameter point (``±inf`` where the spec gives none)."""
        model = self.spec.model

        def ev(e, default):
            return default if e is None else e.evaluate(values)

        xmin = np.array([ev(s.minimum, -math.inf) for s in model.states])
        xmax = np.array([ev(s.maximum, math.inf) for s in model.states])
        umin = np.array([ev(s.minimum, -math.inf) for s in model.inputs])
        umax = np.array([ev(s.maximum, math.inf) for s in model.inputs])
        return xmin, xmax, umin, umax

    # -- functions (batched) --------------------------------------------------------------------
    def f(self, x: np.ndarray, u: np.ndarray, params: Sequence) -> np.ndarray:
        """``dx/dt``, shape ``(n, B)``."""
        return _stack(self._f(*x, *u, *params), x.shape[1:])

    def h(self, x: np.ndarray, u: np.ndarray, params: Sequence) -> np.ndarray:
        """Outputs, shape ``(p, B)``."""
        return _stack(self._h(*x, *u, *params), x.shape[1:])

    def ydot(self, x: np.ndarray, u: np.ndarray, params: Sequence) -> np.ndarray:
        """``dh/dx · f``: the exact output derivative (used by a continuous derivative action)."""
        return _stack(self._ydot(*x, *u, *params), x.shape[1:])

    def jacobians(self, x: np.ndarray, u: np.ndarray, params: Sequence) -> tuple[np.ndarray, ...]:
        """``A, B, C, D`` at ``B`` points, each of shape ``(B, rows, cols)``."""
        batch = x.shape[1:]
        out = []
        for fun, (rows, cols) in zip(self._jac, self._shapes, strict=True):
            flat = _stack(fun(*x, *u, *params), batch)  # (rows*cols, B)
            out.append(np.moveaxis(flat.reshape(rows, cols, *batch), (0, 1), (-2, -1)))
        return tuple(out)


@dataclass(frozen=True)
class OperatingPoints:
    """``B`` operating points: equilibrium states/inputs ``(n, B)``/``(m, B)`` and limits."""

    values: dict[str, np.ndarray]  # parameter -> (B,)
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray  # (p, B)
    xmin: np.ndarray
    xmax: np.ndarray
    umin: np.ndarray
    umax: np.ndarray

    @property
    def size(self) -> int:
        return self.x0.shape[1]


def operating_points(plant: NonlinearPlant, points: Sequence) -> OperatingPoints:
    """Stack :class:`~maglev_design.model.plant.PlantPoint` values (equilibrium, limits) into arrays."""
    if any(p.equilibrium is None for p in points):
        raise ModelError(
            "simulation needs the operating point of the nonlinear model", key="operating_point"
        )
    x0 = np.array([[p.equilibrium.values[s] for p in points] for s in plant.states], dtype=float)
    u0 = np.array([[p.equilibrium.values[s] for p in points] for s in plant.inputs], dtype=float)
    names = plant.parameter_names
    values = {k: np.array([float(p.values[k]) for p in points]) for k in names}
    bounds = [plant.bounds(p.values) for p in points]
    xmin, xmax, umin, umax = (np.stack([b[i] for b in bounds], axis=1) for i in range(4))
    y0 = plant.h(x0, u0, [values[k] for k in names])
    return OperatingPoints(values, x0, u0, y0, xmin, xmax, umin, umax)
