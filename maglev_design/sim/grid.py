"""Equilibrium and Jacobians of a spec's model at many parameter points at once (batched)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from maglev_design.sim.plant import NonlinearPlant


class GridLinearizer:
    """Equilibrium and Jacobians of a spec's model at many parameter points at once.

    The equilibrium unknowns (``operating_point.solve``) are found by a batched Gauss-Newton
    iteration on ``f(x, u) = 0`` with the plant's Jacobians (the numeric plan's, or lambdified
    while it is cold: :class:`~maglev_design.sim.plant.NonlinearPlant`), started at the nominal
    equilibrium (so every point continues the nominal root); points where it does not converge,
    or lands outside the states'/inputs' bounds, are tried again from other starts, batched too
    (see :meth:`linearize`).  The derived constants, fixed values and bounds are the spec's
    expressions evaluated with numpy (:mod:`maglev_design.sim.arrays`), so no sympy is needed.
    ``tests/test_sweep_routes.py`` checks the validity against the exact per-point roots of
    :class:`~maglev_design.model.plant.PlantBuilder`; ``tests/test_sweep_plan.py`` the numbers
    against the lambdified route.
    """

    def __init__(
        self, spec, plant: NonlinearPlant | None = None, nominal: Mapping[str, float] | None = None
    ):
        from maglev_design.sim.arrays import compile_expression

        self.spec = spec
        self.plant = plant or NonlinearPlant(spec)
        op = spec.operating_point
        names = self.plant.parameter_names

        def fn(expr):
            # a numpy function of the constants in the plant's order (as lambdify's was)
            tree = compile_expression(expr)
            return lambda *values: tree(dict(zip(names, values, strict=True)))

        self._derived = [(d.name, fn(d.expression)) for d in spec.derived]
        self._fixed = {name: fn(e) for name, e in op.fixed}
        self._solve = tuple(op.solve)
        if nominal is None:
            from maglev_design.model.plant import PlantBuilder

            nominal = PlantBuilder(spec).at().equilibrium.values
        self._start = {k: float(nominal[k]) for k in self._solve}
        self._bounds = [
            (
                sgn.name,
                fn(sgn.minimum) if sgn.minimum is not None else None,
                fn(sgn.maximum) if sgn.maximum is not None else None,
            )
            for sgn in spec.model.states + spec.model.inputs
        ]

    @property
    def _sym(self):
        """The plant's symbolic model (sympy; only for callers that want the expressions)."""
        return self.plant._symbolic[0]

    def values(self, overrides: Mapping[str, np.ndarray], size: int) -> dict[str, np.ndarray]:
        """Parameter and derived values (arrays of ``size``) with ``overrides`` applied."""
        vals = {p.name: np.full(size, p.value) for p in self.spec.parameters}
        for k, v in overrides.items():
            vals[k] = np.broadcast_to(np.asarray(v, dtype=float), (size,)).copy()
        for name, _ in self._derived:
            vals.setdefault(name, np.zeros(size))
        for name, fun in self._derived:
            vals[name] = np.broadcast_to(
                np.asarray(fun(*[vals[k] for k in self.plant.parameter_names]), float), (size,)
            )
        return vals

    def linearize(self, overrides: Mapping[str, np.ndarray], size: int):
        """``(valid (N,), x0 (n,N), u0 (m,N), A, B, C, D, values)``; ``valid`` False where no equilibrium.

        ``valid``: an equilibrium with every state and input inside its ``min``/``max`` bounds
        (fixed and solved ones alike).  Newton starts at the nominal equilibrium; the points it
        misses or leaves outside the bounds are tried again, batched, from the other starts of
        :meth:`_starts` (the mirrored root of a square law first), the first root inside the
        bounds kept.
        """
        vals = self.values(overrides, size)
        params = [vals[k] for k in self.plant.parameter_names]
        fixed = {
            k: np.broadcast_to(np.asarray(f(*params), float), (size,)).copy()
            for k, f in self._fixed.items()
        }
        starts = self._starts()
        with np.errstate(all="ignore"):
            sig = self._newton(fixed, params, starts[0], size)
            valid = self._valid(sig, params)
            hopeless = ~self._inside(fixed, params)  # a fixed state outside its bounds stays there
            for start in starts[1:]:
                again = np.nonzero(~valid & ~hopeless)[0]
                if not again.size:
                    break
                sub = [p[again] for p in params]
                sig2 = self._newton({k: v[again] for k, v in fixed.items()}, sub, start, again.size)
                ok = self._valid(sig2, sub)
                for k in self._solve:
                    sig[k][again[ok]] = sig2[k][ok]
                valid[again[ok]] = True
            plant = self.plant
            x0 = np.array([sig[k] for k in plant.states], dtype=float)
            u0 = np.array([sig[k] for k in plant.inputs], dtype=float)
            A, B, C, D = plant.jacobians(np.nan_to_num(x0), np.nan_to_num(u0), params)
        valid &= np.all(np.isfinite(A), axis=(1, 2)) & np.all(np.isfinite(B), axis=(1, 2))
        return valid, x0, u0, A, B, C, D, vals

    def _starts(self) -> list[dict[str, float]]:
        """Newton's starts: the nominal equilibrium, its mirror image (``i**2`` laws have a root of
        each sign), a tenth and ten times it, and the middle of each bounded unknown's range."""
        nominal = self._start
        starts = [nominal, {k: -v for k, v in nominal.items()}]
        starts += [{k: f * v for k, v in nominal.items()} for f in (0.1, 10.0)]
        bounds = {name: (lo, hi) for name, lo, hi in self._bounds}
        mid = {}
        one = self.values({}, 1)
        defaults = [one[k] for k in self.plant.parameter_names]
        for k, v in nominal.items():
            lo, hi = bounds.get(k, (None, None))
            a = float(np.asarray(lo(*defaults), float).ravel()[0]) if lo is not None else None
            b = float(np.asarray(hi(*defaults), float).ravel()[0]) if hi is not None else None
            mid[k] = (a + b) / 2 if a is not None and b is not None else v
        if mid != nominal:
            starts.append(mid)
        return starts

    def _newton(self, fixed, params, start: Mapping[str, float], size: int) -> dict:
        """Gauss-Newton on ``f(x, u) = 0`` for the unknowns, batched, from ``start``."""
        plant = self.plant
        names = [*plant.states, *plant.inputs]
        sig = {k: v.copy() for k, v in fixed.items()}
        for k in self._solve:
            sig[k] = np.full(size, start[k])
        cols = [names.index(k) for k in self._solve]
        for _ in range(60):
            x = np.array([sig[k] for k in plant.states])
            u = np.array([sig[k] for k in plant.inputs])
            res = plant.f(x, u, params)  # (n, N)
            A, B, _, _ = plant.jacobians(x, u, params)
            J = np.concatenate([A, B], axis=2)[:, :, cols]  # (N, n, k)
            step = (np.linalg.pinv(J) @ res.T[:, :, None])[..., 0]  # (N, k)
            for j, k in enumerate(self._solve):
                sig[k] = sig[k] - step[:, j]
            if np.all(
                np.abs(step) <= 1e-13 * (1 + np.abs(np.array([sig[k] for k in self._solve]).T))
            ):
                break
        return sig

    def _valid(self, sig, params) -> np.ndarray:
        """Where ``sig`` is an equilibrium (small residual) inside every bound."""
        plant = self.plant
        x0 = np.array([sig[k] for k in plant.states], dtype=float)
        u0 = np.array([sig[k] for k in plant.inputs], dtype=float)
        res = plant.f(x0, u0, params)
        scale = np.maximum(1.0, np.max(np.abs(plant.f(x0, u0 * 0, params)), axis=0))
        valid = np.all(np.isfinite(res), axis=0) & (np.max(np.abs(res), axis=0) <= 1e-8 * scale)
        return valid & self._inside(sig, params)

    def _inside(self, sig, params) -> np.ndarray:
        """Where the signals of ``sig`` (those it has) are inside their bounds."""
        size = next(iter(params)).size if params else 1
        ok = np.ones(size, dtype=bool)
        for name, lo, hi in self._bounds:
            if name not in sig:
                continue
            v = sig[name]
            if lo is not None:
                ok &= v >= np.asarray(lo(*params), float)
            if hi is not None:
                ok &= v <= np.asarray(hi(*params), float)
        return ok
