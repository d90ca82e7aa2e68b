"""The closed loop's right-hand side from numbers: the model's plan and the loop's matrices.

The first route of :func:`maglev_design.sim.rhs.compile_run` (issue 17).  The second, the sympy
route, builds the same loop as one symbolic expression and lambdifies it; that costs the sympy
import (0.3-0.6 s) and 0.1 s of symbolic work per run, more than integrating a second of the MLS
loop.  Here the loop is written out as straight-line Python source from numbers and trees:

* the nonlinear plant: ``f`` from the model's numeric plan (:mod:`maglev_design.model.plan`, the
  sympy expressions kept as strings for the restricted parser), the output ``h`` from the spec's
  own trees, ``dy/dt = sum_i dh/dx_i * f_i`` from the plan's ``C`` row, each with the run's
  parameter values folded in (:func:`~maglev_design.sim.arrays.scalar_source`);
* the linearised plant ``A dx + B du``, the law ``(Ac, Bc, Cc, Dc)`` and the forward/feedback
  blocks as sums of their nonzero entries.

The source holds generated names, number literals and the functions of
:data:`~maglev_design.sim.arrays.SCALAR_NAMESPACE` only (no spec text, nothing else in scope),
the same kind of function ``sympy.lambdify`` writes; a closure per node instead costs four times
as much per step.  The arithmetic is the symbolic route's, only the order of the roundings
differs (``tests/test_sim_numeric_rhs.py`` compares both routes at random states to 1e-12 and
whole runs to 1e-9).  What this route cannot express returns ``None`` and the caller takes the
sympy route: no plan (cold, or switched off), an output that depends on the input, a constant
subexpression without a finite value at these parameters.

Only numpy and the standard library are imported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from maglev_design.sim.arrays import (
    UNFOLDABLE,
    compile_source,
    literal,
    needed_expressions,
    scalar_source,
)


# -- sources of small linear maps ------------------------------------------------------------------
def _num(value: float) -> str:
    text = literal(value)
    return f"({text})" if text.startswith("-") else text


def _dot(coefs, names: Sequence[str]) -> str:
    """``sum_j a_j names[j]`` over the nonzero ``a_j`` in column order (``names[j] == "0"``: a
    zero entry, left out), ``"0"`` when nothing is left."""
    terms = [
        _times(float(a), s)
        for a, s in zip(np.asarray(coefs, dtype=float).reshape(-1), names, strict=True)
        if a != 0.0 and s != "0"
    ]
    out = terms[0] if terms else "0"
    for t in terms[1:]:
        out = f"({out} + {t})"
    return out


def _times(a: float, s: str) -> str:
    """``a * s`` (``1.0 * s`` is ``s`` and ``-1.0 * s`` is ``-s`` exactly, infinities and NaN
    included, so those multiplications are left out)."""
    if a == 1.0:
        return s
    return f"(-{s})" if a == -1.0 else f"({_num(a)} * {s})"


def _plus(a: str, b: str) -> str:
    if a == "0":
        return b
    return a if b == "0" else f"({a} + {b})"


class _Blocks:
    """A series chain of block state spaces of run ``b`` (``None``: a unit path) on the state
    slots ``names``: ``out(e) = C z + D e`` and ``dz(e) = A z + B e`` as sources."""

    def __init__(self, blk, b: int, names: list[str]):
        self.present, self.names = blk is not None, names
        if self.present:
            self.A, self.B, self.C, self.D = (np.asarray(m[b], dtype=float) for m in blk)

    def out(self, e: str) -> str:
        if not self.present:
            return e
        head = _dot(self.C[0], self.names) if self.names else "0"
        return _plus(head, _dot(self.D[0], [e]))

    def rate(self, dz: list[str], e: str) -> str:
        """``C dz/dt + D de/dt``: the output's rate from the states' rates ``dz`` and ``e``'s."""
        if not self.present:
            return e
        return _plus(_dot(self.C[0], dz) if dz else "0", _dot(self.D[0], [e]))

    def dz(self, e: str) -> list[str]:
        return [
            _plus(_dot(self.A[i], self.names), _dot(self.B[i], [e])) for i in range(len(self.names))
        ]


# -- the plant -------------------------------------------------------------------------------------
def _is_zero(tree: tuple) -> bool:
    return tree[0] == "num" and tree[1] == 0


def _names(tree: tuple) -> set[str]:
    kind = tree[0]
    if kind == "name":
        return {tree[1]}
    if kind == "neg":
        return _names(tree[1])
    if kind == "call":
        return set().union(*(_names(a) for a in tree[2]))
    if kind == "ops":
        return _names(tree[1]).union(*(_names(t) for _, t in tree[2]))
    return set()


class _Model:
    """Sources of the plant on the state slots ``z0..``, the deviations ``d0..`` and the input
    ``u`` (deviation ``du``): ``lines`` define ``y`` and ``dev = y - y0``; ``rate`` is ``dy/dt``;
    ``f`` the derivatives."""

    lines: list[str]
    rate: str | None
    f: list[str]


def _linear_model(ops, b: int, lin) -> _Model:
    """The linearisation ``dx/dt = A dx + B du``, ``y = y0 + C dx`` (``dev`` is ``C dx``)."""
    A, B, C = (np.asarray(m[b], dtype=float) for m in lin)
    n = A.shape[0]
    d = [f"d{i}" for i in range(n)]
    m = _Model()
    m.lines = [f"dev = {_dot(C[0], d)}", f"y = ({_num(float(ops.y0[0, b]))} + dev)"]
    m.rate = _dot((C @ A)[0], d)
    m.f = [_plus(_dot(A[i], d), _dot(B[i], ["du"])) for i in range(n)]
    return m


def _nonlinear_model(plant, ops, b: int, *, derivative: bool) -> _Model | None:
    """The model from its plan with the parameters of run ``b`` folded in, or ``None``."""
    plan, model = getattr(plant, "plan", None), plant.spec.model
    if plan is None or model is None or len(model.inputs) != 1:
        return None
    inputs, output = set(plant.inputs), model.outputs[0].equation
    steps = needed_expressions(model, set(output.symbols))
    if inputs & (set(output.symbols) | {s for _, t in steps for s in _names(t)}):
        return None  # y = h(x, u): the loop would be implicit (the sympy route cannot run it)
    terms = [
        (c.tree, e.tree)
        for c, e in zip(plan["jacobian"][2][0], plan["f"], strict=True)
        if not _is_zero(c.tree)
    ]
    if derivative and any(inputs & (_names(c) | _names(e)) for c, e in terms):
        return None
    consts = {k: float(v[b]) for k, v in ops.values.items()}
    names = {s: f"z{i}" for i, s in enumerate(plant.states)} | {plant.inputs[0]: "u"}
    m = _Model()
    try:
        local, m.lines = dict(consts), []
        for k, (name, tree) in enumerate(steps):  # named expressions of constants fold away
            src = scalar_source(tree, names, local)
            if isinstance(src, str):
                m.lines.append(f"e{k} = {src}")
                names = {**names, name: f"e{k}"}
            else:
                local[name] = src
        y0 = _num(float(ops.y0[0, b]))
        m.lines += [f"y = {_src(output.tree, names, local)}", f"dev = (y - {y0})"]
        m.f = [_src(e.tree, names, consts) for e in plan["f"]]
        parts = [f"({_src(c, names, consts)} * {_src(e, names, consts)})" for c, e in terms]
    except UNFOLDABLE:
        return None
    m.rate = _sum(parts)
    return m


def _src(tree, names, consts) -> str:
    out = scalar_source(tree, names, consts)
    return out if isinstance(out, str) else _num(out)


def _sum(parts: list[str]) -> str:
    out = parts[0] if parts else "0"
    for p in parts[1:]:
        out = f"({out} + {p})"
    return out


# -- the loop --------------------------------------------------------------------------------------
class _Loop:
    """The run's state layout, plant, blocks and input limits, as sources."""

    def __init__(self, plant, ops, b: int, law, fw, fb, *, linear: bool, lin):
        self.n = ops.x0.shape[0]
        nf = fw[0].shape[-1] if fw is not None else 0
        nb = fb[0].shape[-1] if fb is not None else 0
        slots = [f"z{i}" for i in range(self.n + nf + nb)]
        self.fw = _Blocks(fw, b, slots[self.n : self.n + nf])
        self.fb = _Blocks(fb, b, slots[self.n + nf :])
        self.slots = slots
        self.x0 = [float(v) for v in ops.x0[:, b]]
        self.y0, self.u0 = float(ops.y0[0, b]), float(ops.u0[0, b])
        lo, hi = (-math.inf, math.inf) if linear else (float(ops.umin[0, b]), float(ops.umax[0, b]))
        self.lo, self.hi = lo, hi
        derivative = law.dt is None and law.derivative
        self.model = (
            _linear_model(ops, b, lin)
            if linear
            else _nonlinear_model(plant, ops, b, derivative=derivative)
        )

    def head(self) -> list[str]:
        """The deviations ``d_i = x_i - x0_i``, ``y`` and ``dev``."""
        d = [f"d{i} = (z{i} - {_num(x)})" for i, x in enumerate(self.x0)]
        return d + self.model.lines

    def actuator(self, v: str) -> list[str]:
        """``du``, ``raw = u0 + du`` and ``u``: the law output through the forward blocks,
        clipped to the input limits."""
        u = "raw"
        if math.isfinite(self.lo):
            u = f"_max({u}, {_num(self.lo)})"
        if math.isfinite(self.hi):
            u = f"_min({u}, {_num(self.hi)})"
        return [f"du = {self.fw.out(v)}", f"raw = ({_num(self.u0)} + du)", f"u = {u}"]

    def plant_rates(self, v: str) -> list[str]:
        """``dx/dt`` and the forward blocks' rates (the input ``v``) as sources."""
        return [*self.model.f, *self.fw.dz(v)]


def _function(name: str, args: list[str], lines: list[str], result: str) -> str:
    body = "".join(f"    {line}\n" for line in lines)
    return f"def {name}({', '.join(args)}):\n{body}    return {result}\n"


def _continuous(loop: _Loop, law, wf: float):
    """``rhs(z..., r)`` and ``out(z..., r) -> (y, u, u_unclipped, v)``,
    ``z = [x, xf, xb, xc, rf]``."""
    n, fb = loop.n, loop.fb
    nc = law.A.shape[0]
    xc = [f"z{len(loop.slots) + k}" for k in range(nc)]
    rf = f"z{len(loop.slots) + nc}"
    args = [*loop.slots, *xc, rf, "r"]
    y0 = _num(loop.y0)
    lines = [*loop.head(), f"ym = {fb.out('dev')}"]
    dzb = fb.dz("dev")
    if law.derivative:
        lines += [f"b{j} = {s}" for j, s in enumerate(dzb)]
        lines.append(f"rate = {loop.model.rate}")
        ymd = fb.rate([f"b{j}" for j in range(len(dzb))], "rate")
        w = [f"({rf} - {y0})", "ym", *(f"d{i}" for i in range(n)), f"({_num(wf)} * (r - {rf}))"]
        lines += [f"w{j} = {s}" for j, s in enumerate(w)] + [f"w{len(w)} = {ymd}"]
        w_names = [f"w{j}" for j in range(len(w) + 1)]
        dzb = [f"b{j}" for j in range(len(dzb))]
    else:
        lines.append(f"w0 = (r - {y0})")
        w_names = ["w0", "ym", *(f"d{i}" for i in range(n)), "0", "0"]
    v = _plus(_dot(law.C[0], xc) if nc else "0", _dot(law.D[0], w_names))
    lines += [f"v = {v}", *loop.actuator("v")]
    dzc = [_plus(_dot(law.A[k], xc), _dot(law.B[k], w_names)) for k in range(nc)]
    drf = w_names[2 + n] if law.derivative else "0"
    rates = [*loop.plant_rates("v"), *dzb, *dzc, drf]
    src = _function("rhs", args, lines, f"[{', '.join(rates)}]")
    src += _function("out", args, lines, "(y, u, raw, v)")
    return _compiled(src, ("rhs", "out"), len(args) - 1) + (None,)


def _sampled(loop: _Loop):
    """``rhs(zc..., v)``, ``out(zc..., v) -> (u, u_unclipped)`` and ``meas(zc...) -> (y, y_m)``
    of a sampled law held between samples, ``zc = [x, xf, xb]``."""
    head = (
        loop.head()
        if loop.fb.names
        else [f"d{i} = (z{i} - {_num(x)})" for i, x in enumerate(loop.x0)]
    )
    rhs_lines = [*head, *loop.actuator("vh")]
    rates = [*loop.plant_rates("vh"), *loop.fb.dz("dev")]
    args = [*loop.slots, "vh"]
    src = _function("rhs", args, rhs_lines, f"[{', '.join(rates)}]")
    src += _function("out", args, loop.actuator("vh"), "(u, raw)")
    src += _function("meas", loop.slots, [*loop.head(), f"ym = {loop.fb.out('dev')}"], "(y, ym)")
    return _compiled(src, ("rhs", "out", "meas"), len(args) - 1)


def _rk4(n_state: int) -> str:
    """A classical Runge-Kutta step of the generated ``rhs`` (its parameter at the start, middle
    and end), written out: the arithmetic of :func:`~maglev_design.sim.integrate.rk4_step`
    operation for operation (the same roundings), without its lists and ``zip`` per stage."""
    z = [f"z{i}" for i in range(n_state)]
    stage = [[f"{k}{i}" for i in range(n_state)] for k in "abcd"]

    def call(prev, scale, p):
        if prev is None:
            args = z
        else:
            args = [f"{zi} + {scale} * {d}" for zi, d in zip(z, prev, strict=True)]
        return f"rhs({', '.join([*args, p])})"

    lines = [
        "h2, h6 = 0.5 * h, h / 6",
        f"{', '.join(stage[0])}, = {call(None, '', 'p0')}",
        f"{', '.join(stage[1])}, = {call(stage[0], 'h2', 'pm')}",
        f"{', '.join(stage[2])}, = {call(stage[1], 'h2', 'pm')}",
        f"{', '.join(stage[3])}, = {call(stage[2], 'h', 'p1')}",
    ]
    new = [f"z{i} + h6 * (a{i} + 2 * b{i} + 2 * c{i} + d{i})" for i in range(n_state)]
    return _function("rk4", [*z, "h", "p0", "pm", "p1"], lines, f"[{', '.join(new)}]")


def _compiled(src: str, names: tuple[str, ...], n_state: int) -> tuple:
    """The generated functions ``names``; ``rhs`` carries its written-out RK4 step as ``rk4``."""
    fns = compile_source(src + _rk4(n_state), [*names, "rk4"])
    fns[0].rk4 = fns[-1]
    return tuple(fns[:-1])


def numeric_run(plant, ops, b: int, law, fw, fb, *, linear: bool, lin, wf: float):
    """:func:`~maglev_design.sim.rhs.compile_run` without sympy, or ``None`` when this route
    cannot express the run (then the caller takes the sympy route)."""
    try:
        loop = _Loop(plant, ops, b, law, fw, fb, linear=linear, lin=lin)
        if loop.model is None:
            return None
        return _continuous(loop, law, wf) if law.dt is None else _sampled(loop)
    except UNFOLDABLE:
        return None


def numeric_sampled_law(law) -> Callable:
    """``f(xc..., r, y, x...) -> [v, xc_next...]`` of a sampled law (its matrices' sums)."""
    nc = law.A.shape[0]
    xc = [f"c{k}" for k in range(nc)]
    w = [f"w{j}" for j in range(2 + law.n_states)]
    W = [*w, "0", "0"]
    v = _plus(_dot(law.D[0], W), _dot(law.C[0], xc) if nc else "0")
    nxt = [_plus(_dot(law.A[k], xc), _dot(law.B[k], W)) for k in range(nc)]
    src = _function("step", [*xc, *w], [], f"[{', '.join([v, *nxt])}]")
    return compile_source(src, ["step"])[0]


def input_reaches_derivative(plant) -> bool:
    """Whether an output or an output's derivative depends on the input: what a continuous
    derivative action cannot run on.  Decided from the plan's Jacobian strings when they prove
    it does not (``D = 0``, and each ``dh/dx_i`` is zero or free of the input with ``df_i/du = 0``:
    the symbolic derivatives vanish term by term), else by the plant's symbolic test."""
    plan = getattr(plant, "plan", None)
    if plan is not None:
        _, B, C, D = plan["jacobian"]
        inputs = set(plant.inputs)

        def quiet(i: int, c) -> bool:
            return _is_zero(c.tree) or (
                not inputs & c.symbols and all(_is_zero(e.tree) for e in B[i])
            )

        if all(_is_zero(e.tree) for row in D for e in row) and all(
            quiet(i, c) for row in C for i, c in enumerate(row)
        ):
            return False
    return plant.derivative_depends_on_input or plant.output_depends_on_input
