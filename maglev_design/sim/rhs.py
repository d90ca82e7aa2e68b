"""The closed loop's right-hand side of one run: numeric first, else symbolic and lambdified.

State of a continuous run: ``z = [x, xf, xb, xc, rf]`` (plant, forward blocks, feedback blocks,
law, reference prefilter); of a sampled run ``zc = [x, xf, xb]`` with the law stepped apart.

:func:`compile_run` takes the numeric route (:mod:`maglev_design.sim.numeric_rhs`: the model's
plan and the loop's matrices, no sympy) when it can express the run, else the symbolic route
below: the loop built as one sympy expression and lambdified (math module).  The symbolic route
is also the numeric one's second route in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from maglev_design.sim.law import Law
from maglev_design.sim.plant import OperatingPoints


def _mat(sympy, M) -> object:
    return (
        sympy.Matrix(np.asarray(M, dtype=float).tolist())
        if np.size(M)
        else sympy.zeros(*np.shape(M))
    )


@dataclass(frozen=True)
class _Loop:
    """Symbols and expressions of one run, before the law is attached."""

    zx: list
    zf: list
    zb: list
    us: tuple
    f: list  # plant dx/dt
    y: object  # plant output
    y0: float
    ydot: object  # dy/dt of the plant output
    ym: object  # measured (fed-back) output deviation
    dzb: list  # feedback-block dynamics
    xdev: list  # state deviations from the operating point


def _linearised_plant(sympy, x0, u0, y0, A, B, C):
    """``(xs, us, f, h, ydot)`` of the linear plant ``A dx + B du`` around ``(x0, u0, y0)``."""
    n = x0.shape[0]
    xs = sympy.symbols(f"x0:{n}", real=True)
    us = sympy.symbols("u0:1", real=True)
    dx = sympy.Matrix(xs) - _mat(sympy, x0.reshape(-1, 1))
    du = sympy.Matrix(us) - _mat(sympy, u0.reshape(-1, 1))
    f = list(_mat(sympy, A) * dx + _mat(sympy, B) * du)
    h = [y0 + (_mat(sympy, C) * dx)[0]]
    ydot = [(_mat(sympy, C @ A) * dx)[0]]
    return xs, us, f, h, ydot


def _feedback_measurement(sympy, fb, b, zb, ydev):
    """``(y_m, dzb)``: the output deviation through the feedback blocks and their dynamics."""
    if fb is None:
        return ydev, []
    nb = len(zb)
    Ab, Bb, Cb, Db = (np.asarray(m[b]) for m in fb)
    ym = (
        (_mat(sympy, Cb) * sympy.Matrix(zb))[0] + float(Db[0, 0]) * ydev
        if nb
        else float(Db[0, 0]) * ydev
    )
    dzb = list(_mat(sympy, Ab) * sympy.Matrix(zb) + _mat(sympy, Bb) * ydev) if nb else []
    return ym, dzb


def _open_loop(plant, ops: OperatingPoints, b: int, fw, fb, *, linear: bool, lin) -> _Loop:
    import sympy

    n = ops.x0.shape[0]
    x0, u0 = ops.x0[:, b], ops.u0[:, b]
    y0 = float(ops.y0[0, b])
    if linear:
        A, B, C = (np.asarray(m[b], dtype=float) for m in lin)
        xs, us, f, h, ydot = _linearised_plant(sympy, x0, u0, y0, A, B, C)
    else:
        xs, us, f, h, ydot = plant.expressions({k: float(v[b]) for k, v in ops.values.items()})
    nf = fw[0].shape[-1] if fw is not None else 0
    nb = fb[0].shape[-1] if fb is not None else 0
    zf = list(sympy.symbols(f"xf0:{nf}", real=True)) if nf else []
    zb = list(sympy.symbols(f"xb0:{nb}", real=True)) if nb else []
    y = h[0]
    ym, dzb = _feedback_measurement(sympy, fb, b, zb, y - y0)
    xdev = [xs[i] - float(x0[i]) for i in range(n)]
    return _Loop(list(xs), zf, zb, us, f, y, y0, ydot[0], ym, dzb, xdev)


def _actuator(sympy, fw, b: int, zf, u_op: float, lo: float, hi: float, v):
    """``(u, u_unclipped, dzf)``: the law output through the forward blocks, clipped to the limits."""
    u_dev = v
    dzf = []
    nf = len(zf)
    if fw is not None:
        Af, Bf, Cf, Df = (np.asarray(m[b]) for m in fw)
        u_dev = ((_mat(sympy, Cf) * sympy.Matrix(zf))[0] if nf else 0) + float(Df[0, 0]) * v
        dzf = list(_mat(sympy, Af) * sympy.Matrix(zf) + _mat(sympy, Bf) * v) if nf else []
    raw = u_op + u_dev
    u = raw
    if math.isfinite(lo):
        u = sympy.Max(u, lo)
    if math.isfinite(hi):
        u = sympy.Min(u, hi)
    return u, raw, dzf


def _measured_rate(sympy, loop: _Loop, fb, b: int):
    """``dy_m/dt``: the exact output rate through the feedback blocks (continuous derivative)."""
    if fb is None:
        return loop.ydot
    Ab, Bb, Cb, Db = (np.asarray(m[b]) for m in fb)
    nb = len(loop.zb)
    return ((_mat(sympy, Cb) * sympy.Matrix(loop.dzb))[0] if nb else 0) + float(
        Db[0, 0]
    ) * loop.ydot


def compile_run(
    plant,
    ops: OperatingPoints,
    b: int,
    law: Law,
    fw,
    fb,
    *,
    linear: bool,
    lin,
    wf: float,
    route: str = "auto",
):
    """The run's right-hand side as functions of floats: ``(rhs, out, meas)``.

    Continuous law: ``rhs(z..., r) -> dz`` with ``z = [x, xf, xb, xc, rf]`` and
    ``out(z..., r) -> (y, u, u_unclipped, v)``.  Sampled law: ``rhs(zc..., v) -> dzc`` with
    ``zc = [x, xf, xb]``, ``meas(zc...) -> (y, y_measured)`` and ``out(zc..., v) -> (u, u_unclipped)``.
    ``route``: ``"auto"`` (numeric when it can), ``"numeric"`` (``None`` when it cannot) or
    ``"sympy"``.
    """
    if route != "sympy":
        from maglev_design.sim.numeric_rhs import numeric_run

        funcs = numeric_run(plant, ops, b, law, fw, fb, linear=linear, lin=lin, wf=wf)
        if funcs is not None or route == "numeric":
            return funcs
    return sympy_run(plant, ops, b, law, fw, fb, linear=linear, lin=lin, wf=wf)


def sympy_run(
    plant, ops: OperatingPoints, b: int, law: Law, fw, fb, *, linear: bool, lin, wf: float
):
    """:func:`compile_run`'s symbolic route: one sympy expression, lambdified (math module)."""
    import sympy

    loop = _open_loop(plant, ops, b, fw, fb, linear=linear, lin=lin)
    lo, hi = float(ops.umin[0, b]), float(ops.umax[0, b])
    if linear:
        lo, hi = -math.inf, math.inf

    def actuator(v):
        return _actuator(sympy, fw, b, loop.zf, float(ops.u0[0, b]), lo, hi, v)

    def plant_rhs(u):
        return [e.subs(loop.us[0], u) for e in loop.f]

    if law.dt is None:
        return _continuous_rhs(sympy, loop, law, fb, b, wf, actuator, plant_rhs)
    vh = sympy.symbols("vh", real=True)
    u, raw, dzf = actuator(vh)
    dzx = plant_rhs(u)
    args = [*loop.zx, *loop.zf, *loop.zb, vh]
    rhs = sympy.lambdify(args, [*dzx, *dzf, *loop.dzb], "math", cse=True)
    out = sympy.lambdify(args, [u, raw], "math", cse=True)
    meas = sympy.lambdify([*loop.zx, *loop.zf, *loop.zb], [loop.y, loop.ym], "math", cse=True)
    return rhs, out, meas


def _continuous_rhs(sympy, loop: _Loop, law: Law, fb, b, wf, actuator, plant_rhs):
    """A continuous law inside the loop: ``w = [r, y_m, x, dr/dt, dy_m/dt]`` (prefiltered ``r``)."""
    nc = law.A.shape[0]
    zc = list(sympy.symbols(f"xc0:{nc}", real=True)) if nc else []
    r, rf = sympy.symbols("r rf", real=True)
    deriv = law.derivative
    if deriv:
        ymd = _measured_rate(sympy, loop, fb, b)
        w = [rf - loop.y0, loop.ym, *loop.xdev, wf * (r - rf), ymd]
    else:
        w = [r - loop.y0, loop.ym, *loop.xdev, 0, 0]
    W = sympy.Matrix(w)
    v = (_mat(sympy, law.C) * sympy.Matrix(zc))[0] if nc else 0
    v = v + (_mat(sympy, law.D) * W)[0]
    u, raw, dzf = actuator(v)
    dzx = plant_rhs(u)
    dzc = list(_mat(sympy, law.A) * sympy.Matrix(zc) + _mat(sympy, law.B) * W) if nc else []
    dz = [*dzx, *dzf, *loop.dzb, *dzc, wf * (r - rf) if deriv else sympy.Integer(0)]
    args = [*loop.zx, *loop.zf, *loop.zb, *zc, rf, r]
    rhs = sympy.lambdify(args, dz, "math", cse=True)
    out = sympy.lambdify(args, [loop.y, u, raw, v], "math", cse=True)
    return rhs, out, None


def compile_sampled_law(law: Law):
    """``f(xc..., r, y, x...) -> (v, xc_next...)`` of a sampled law (its matrices as rows)."""
    from maglev_design.sim.numeric_rhs import numeric_sampled_law

    return numeric_sampled_law(law)


def sympy_sampled_law(law: Law):
    """:func:`compile_sampled_law` lambdified from sympy (math module): the tests' second route."""
    import sympy

    nc = law.A.shape[0]
    xc = sympy.Matrix(sympy.symbols(f"c0:{nc}", real=True)) if nc else sympy.zeros(0, 1)
    w = sympy.Matrix(sympy.symbols(f"w0:{2 + law.n_states}", real=True))
    W = w.col_join(sympy.zeros(2, 1))
    v = (_mat(sympy, law.D) * W)[0] + ((_mat(sympy, law.C) * xc)[0] if nc else 0)
    nxt = list(_mat(sympy, law.A) * xc + _mat(sympy, law.B) * W) if nc else []
    return sympy.lambdify([*xc, *w], [v, *nxt], "math")
