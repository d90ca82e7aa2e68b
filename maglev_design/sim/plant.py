"""The spec's nonlinear model as numpy functions, batched over parameter points.

``f(x, u)`` and the Jacobians come from the model's numeric plan
(:mod:`maglev_design.model.plan`: the sympy expressions :class:`~maglev_design.model.plant.PlantBuilder`
linearises, kept as strings for the restricted parser) compiled for numpy by
:mod:`maglev_design.sim.arrays`, so a sweep after a design never imports sympy.  Without a plan
(cold, or a model the plan cannot express) they are ``sympy.lambdify`` of those expressions, as
``h``, ``dh/dt`` and the symbolic right-hand side of a simulation always are (built on first use;
the spec strings went through the restricted parser, and lambdify turns sympy objects, never spec
text, into numpy code).  Every function takes arrays: states ``(n, B)``, inputs ``(m, B)`` and
parameter values of shape ``(B,)`` (or scalars), so one call evaluates ``B`` operating points at
once.
"""

from __future__ import annotations

import functools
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

    def __init__(self, spec: Spec, *, plan: bool = True):
        if spec.model is None:
            raise ModelError(
                "simulation needs a nonlinear model (the spec gives a linear plant only)",
                key="model",
            )
        self.spec = spec
        model = spec.model
        self.states = model.state_names
        self.inputs = model.input_names
        self.outputs = tuple(o.name for o in model.outputs)
        #: the symbolic model's constants, in its order: the parameters, then the derived ones
        self.parameter_names = tuple(p.name for p in spec.parameters) + tuple(
            d.name for d in spec.derived
        )
        self.n, self.m, self.p = len(self.states), len(self.inputs), len(self.outputs)
        self._shapes = [(self.n, self.n), (self.n, self.m), (self.p, self.n), (self.p, self.m)]
        self._lambdas: dict = {}
        #: the model's parsed numeric plan (None: cold, switched off, or no operating point);
        #: the simulator builds its right-hand side from it (:mod:`maglev_design.sim.numeric_rhs`)
        from maglev_design.model.plan import load_plan  # None while cold or without a model

        self.plan = load_plan(spec) if plan else None
        numeric = _planned_functions(self.plan, self._args()) if self.plan is not None else None
        #: where ``f`` and the Jacobians come from: ``"plan"`` (sympy never imported) or ``"sympy"``
        self.route = "sympy" if numeric is None else "plan"
        self._f, self._jac = numeric or self._lambdified("numeric")

    def _args(self) -> list[str]:
        return [*self.states, *self.inputs, *self.parameter_names]

    @functools.cached_property
    def _symbolic(self):
        """``(SymbolicModel, dy/dt expressions)``: the sympy model, built on first use (``f`` and
        the Jacobians without a numeric plan; ``h``, ``dh/dt``, the input-dependence flags and
        :meth:`expressions` always: the simulator's right-hand side is symbolic anyway)."""
        import sympy

        from maglev_design.model.nonlinear import symbolic_model

        sym = symbolic_model(self.spec.model, list(self.parameter_names))
        assert tuple(sym.parameters) == self.parameter_names
        ydot = [
            sum(
                (sympy.diff(h, x) * fx for x, fx in zip(sym.states, sym.f, strict=True)),
                sympy.Integer(0),
            )
            for h in sym.h
        ]
        return sym, ydot

    def _lambdified(self, what: str):
        """``sympy.lambdify`` of ``"numeric"`` (``f`` and ``[A, B, C, D]``), ``"h"`` or ``"ydot"``,
        each built once, when first asked for."""
        if what not in self._lambdas:
            import sympy

            sym, ydot = self._symbolic
            args = [*sym.states, *sym.inputs, *sym.parameters.values()]
            if what == "numeric":
                from maglev_design.model.linearize import jacobians

                fun = (
                    sympy.lambdify(args, list(sym.f), "numpy"),
                    [sympy.lambdify(args, list(M), "numpy") for M in jacobians(sym)],
                )
            else:
                fun = sympy.lambdify(args, list(sym.h) if what == "h" else ydot, "numpy")
            self._lambdas[what] = fun
        return self._lambdas[what]

    @functools.cached_property
    def output_depends_on_input(self) -> bool:
        """Whether an output depends on an input directly (symbolically, ``dh/du != 0``)."""
        import sympy

        sym, _ = self._symbolic
        return any(sympy.diff(h, u) != 0 for h in sym.h for u in sym.inputs)

    @functools.cached_property
    def derivative_depends_on_input(self) -> bool:
        """Whether an output's derivative ``dh/dx · f`` depends on an input (symbolically)."""
        import sympy

        sym, ydot = self._symbolic
        return any(sympy.simplify(sympy.diff(y, u)) != 0 for y in ydot for u in sym.inputs)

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
        """Outputs, shape ``(p, B)`` (with a plan from the spec's own trees, no sympy)."""
        if self.plan is not None:
            return _stack(self._planned_outputs(*x, *u, *params), x.shape[1:])
        return _stack(self._lambdified("h")(*x, *u, *params), x.shape[1:])

    @functools.cached_property
    def _planned_outputs(self):
        """``h`` on numpy arrays from the spec's own trees (:func:`~maglev_design.sim.arrays.model_outputs`)."""
        from maglev_design.sim.arrays import model_outputs

        return model_outputs(self.spec.model, self._args())

    def ydot(self, x: np.ndarray, u: np.ndarray, params: Sequence) -> np.ndarray:
        """``dh/dx · f``: the exact output derivative (used by a continuous derivative action)."""
        return _stack(self._lambdified("ydot")(*x, *u, *params), x.shape[1:])

    def jacobians(self, x: np.ndarray, u: np.ndarray, params: Sequence) -> tuple[np.ndarray, ...]:
        """``A, B, C, D`` at ``B`` points, each of shape ``(B, rows, cols)``."""
        batch = x.shape[1:]
        out = []
        for fun, (rows, cols) in zip(self._jac, self._shapes, strict=True):
            flat = _stack(fun(*x, *u, *params), batch)  # (rows*cols, B)
            out.append(np.moveaxis(flat.reshape(rows, cols, *batch), (0, 1), (-2, -1)))
        return tuple(out)


def _planned_functions(plan: dict, args: list[str]):
    """``(f, [A, B, C, D])`` as positional numpy functions of ``args`` from the model's numeric
    plan (:mod:`maglev_design.model.plan`: the same sympy expressions, kept as strings for the
    restricted parser)."""
    from maglev_design.sim.arrays import positional

    f = positional([e.tree for e in plan["f"]], args)
    jac = [positional([e.tree for row in M for e in row], args) for M in plan["jacobian"]]
    return f, jac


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
