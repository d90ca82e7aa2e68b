"""Fixed-step RK4 integration of one run of the closed loop (continuous law, or sampled with a ZOH).

Sampled laws take ``n_sub`` RK4 steps per sample (at least 4, more when the plant is fast);
continuous laws a step of 1/20 of the fastest closed-loop time constant.  Leaving a state's
``min``/``max`` ends the run (the model is not valid there).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from maglev_design.errors import UsageError
from maglev_design.sim.law import Law, linear_loop
from maglev_design.sim.rhs import compile_run, compile_sampled_law

_DIVERGED = (OverflowError, ValueError, ZeroDivisionError)


@dataclass
class RunRecord:
    """The samples of one run as lists, and why it stopped early (``left``, None: it did not)."""

    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    u: list = field(default_factory=list)
    v: list = field(default_factory=list)
    y: list = field(default_factory=list)
    r: list = field(default_factory=list)
    saturated: list = field(default_factory=list)
    left: str | None = None
    left_at: float | None = None

    def add(self, t, x, u, v, y, r, saturated) -> None:
        self.t.append(t)
        self.x.append(x)
        self.u.append(u)
        self.v.append(v)
        self.y.append(y)
        self.r.append(r)
        self.saturated.append(saturated)

    def diverged(self) -> None:
        self.left, self.left_at = (
            "the state is no longer finite",
            (float(self.t[-1]) if self.t else 0.0),
        )


class ValidRange:
    """The states' ``min``/``max`` at one operating point; ``left(t, x)`` records the first exit."""

    def __init__(self, plant, ops, b: int, record: RunRecord, *, linear: bool) -> None:
        n = ops.x0.shape[0]
        self.n, self.linear, self.record = n, linear, record
        self.xmin, self.xmax = ops.xmin[:, b], ops.xmax[:, b]
        self.names = getattr(plant, "states", None) or [f"x{i + 1}" for i in range(n)]

    def left(self, t, x) -> bool:
        if self.linear:
            return False
        rec = self.record
        for i in range(self.n):
            xi = x[i]
            if not math.isfinite(xi):
                rec.left, rec.left_at = "the state is no longer finite", float(t)
                return True
            if xi < self.xmin[i] or xi > self.xmax[i]:
                side, bound = ("min", self.xmin[i]) if xi < self.xmin[i] else ("max", self.xmax[i])
                rec.left = f"{self.names[i]} = {xi:.6g} passed its {side} {bound:.6g}"
                rec.left_at = float(t)
                return True
        return False


def rk4_step(rhs, z: list, h: float, p0, p_mid, p1) -> list:
    """One classical Runge-Kutta step of ``z' = rhs(z, p)`` with ``p`` at the start, middle, end."""
    h2, h6 = 0.5 * h, h / 6
    d1 = rhs(*z, p0)
    d2 = rhs(*[a + h2 * d for a, d in zip(z, d1, strict=True)], p_mid)
    d3 = rhs(*[a + h2 * d for a, d in zip(z, d2, strict=True)], p_mid)
    d4 = rhs(*[a + h * d for a, d in zip(z, d3, strict=True)], p1)
    return [
        a + h6 * (p + 2 * q + 2 * s + w) for a, p, q, s, w in zip(z, d1, d2, d3, d4, strict=True)
    ]


def stepper(rhs):
    """``step(z, h, p0, p_mid, p1)``: the written-out RK4 step a generated right-hand side
    carries (:mod:`maglev_design.sim.numeric_rhs`, the same arithmetic), else :func:`rk4_step`."""
    fused = getattr(rhs, "rk4", None)
    if fused is None:
        return lambda z, h, p0, p_mid, p1: rk4_step(rhs, z, h, p0, p_mid, p1)
    return lambda z, h, p0, p_mid, p1: fused(*z, h, p0, p_mid, p1)


def simulate_run(
    plant, ops, b, law: Law, reference, t_end, *, linear, lin, fw, fb, h, n_sub
) -> RunRecord:
    """Run ``b`` of the batch: continuous law with step ``h``, or sampled with ``n_sub`` substeps."""
    if law.dt is None:
        if h is None:
            h = continuous_step(law, lin, fw, fb, t_end)
        return _integrate_continuous(plant, ops, b, law, reference, t_end, linear, lin, fw, fb, h)
    if n_sub is None:
        n_sub = substeps_per_sample(lin, fw, fb, law.dt)
    return _integrate_sampled(plant, ops, b, law, reference, t_end, linear, lin, fw, fb, n_sub)


#: integration steps one run may take; ``MAGLEV_MAX_SIM_STEPS`` raises it
MAX_SIM_STEPS = 20_000_000


def max_sim_steps() -> int:
    raw = os.environ.get("MAGLEV_MAX_SIM_STEPS", "")
    return int(raw) if raw.isdigit() and int(raw) > 0 else MAX_SIM_STEPS


def _bounded_steps(t_end: float, step: float, n_sub: int) -> int:
    """``ceil(t_end / step)``, refused before any array is allocated when the run would take more
    than :data:`MAX_SIM_STEPS` integration steps (``n_sub`` of them per step)."""
    count = t_end / step
    limit = max_sim_steps()
    if not math.isfinite(count) or count * n_sub > limit:
        raise UsageError(
            f"a simulated time of {t_end:g} s needs {count * n_sub:.3g} integration steps of "
            f"{step / n_sub:.3g} s, above the limit of {limit:,} steps "
            "(shorten the run or raise MAGLEV_MAX_SIM_STEPS)"
        )
    return int(math.ceil(count))


def _n_block_states(fw, fb) -> tuple[int, int]:
    return (fw[0].shape[-1] if fw is not None else 0, fb[0].shape[-1] if fb is not None else 0)


def _integrate_continuous(plant, ops, b, law, reference, t_end, linear, lin, fw, fb, h):
    n = ops.x0.shape[0]
    nf, nb = _n_block_states(fw, fb)
    rec = RunRecord()
    valid = ValidRange(plant, ops, b, rec, linear=linear)
    rhs, out, _ = compile_run(plant, ops, b, law, fw, fb, linear=linear, lin=lin, wf=1.0 / h)
    steps = _bounded_steps(t_end, h, 1)
    rv = reference(np.arange(2 * steps + 1) * (h / 2)).tolist()
    z = [*ops.x0[:, b].tolist(), *([0.0] * (nf + nb + law.A.shape[0])), float(ops.y0[0, b])]
    every = max(1, steps // 6000)
    step = stepper(rhs)

    def sample(t, z, r):
        yy, u, raw, v = out(*z, r)
        rec.add(t, z[:n], u, v, yy, r, u != raw)

    sample(0.0, z, rv[0])
    try:
        for k in range(steps):
            r2 = rv[2 * k + 2]
            z = step(z, h, rv[2 * k], rv[2 * k + 1], r2)
            t = (k + 1) * h
            stop = valid.left(t, z)
            if (k + 1) % every == 0 or k == steps - 1 or stop:
                sample(t, z, r2)
            if stop:
                break
    except _DIVERGED:
        rec.diverged()
    return rec


def _integrate_sampled(plant, ops, b, law, reference, t_end, linear, lin, fw, fb, n_sub):
    """ZOH of the law output; the new output is applied ``law.delay`` after the sample."""
    n = ops.x0.shape[0]
    nf, nb = _n_block_states(fw, fb)
    T = law.dt
    d_sub = int(round(law.delay / T * n_sub))
    if d_sub > n_sub:
        raise UsageError(f"the computation delay must be between 0 and the sample time T = {T:g} s")
    hs = T / n_sub
    rec = RunRecord()
    valid = ValidRange(plant, ops, b, rec, linear=linear)
    rhs, out, meas = compile_run(plant, ops, b, law, fw, fb, linear=linear, lin=lin, wf=0.0)
    samples = _bounded_steps(t_end, T, n_sub)
    rv = reference(np.arange(samples + 1) * T).tolist()
    y0 = float(ops.y0[0, b])
    z = [*ops.x0[:, b].tolist(), *([0.0] * (nf + nb))]
    x0 = ops.x0[:, b].tolist()
    new_step = getattr(law, "new_step", None)  # a law run by compiled C code (emit/c/sil.py)
    step_law = new_step() if new_step is not None else compile_sampled_law(law)
    xc = [0.0] * law.A.shape[0]
    v_prev, step = 0.0, stepper(rhs)
    try:
        measured = meas(*z)
        for k in range(samples):
            yy, ym = measured  # of this sample's state: computed at the end of the last interval
            v_new, *xc = step_law(*xc, rv[k] - y0, ym, *[z[i] - x0[i] for i in range(n)])
            if k == 0:
                u, raw = out(*z, v_new if d_sub == 0 else v_prev)
                rec.add(0.0, z[:n], u, v_new, yy, rv[0], u != raw)
            z, sat = _hold_interval(step, out, z, hs, n_sub, d_sub, v_new, v_prev)
            t = (k + 1) * T
            stop = valid.left(t, z)
            u, raw = out(*z, v_new)
            measured = meas(*z)
            rec.add(t, z[:n], u, v_new, measured[0], rv[min(k + 1, samples)], sat or u != raw)
            v_prev = v_new
            if stop:
                break
    except _DIVERGED:
        rec.diverged()
    return rec


def _hold_interval(step, out, z, hs, n_sub, d_sub, v_new, v_prev):
    """One sample interval: the old output for ``d_sub`` substeps, then the new one."""
    sat = False
    for j in range(n_sub):
        v = v_new if j >= d_sub else v_prev
        z = step(z, hs, v, v, v)
        if j == d_sub or j == 0:
            uu, rr = out(*z, v)
            sat = sat or uu != rr
    return z, sat


def _fastest(poles) -> float:
    poles = np.asarray(poles, dtype=complex).ravel()
    return float(np.max(np.abs(poles))) if poles.size else 1.0


def first_run(blk):
    """Batched block matrices as a tuple (the form :func:`linear_loop` takes), or None."""
    return None if blk is None else tuple(m for m in blk)


def continuous_step(law: Law, lin, fw, fb, t_end: float) -> float:
    """RK4 step of a continuous law: 1/20 of the fastest closed-loop (or plant) time constant."""
    if lin is not None:
        loop = linear_loop(law, *lin, fwd=first_run(fw), fbk=first_run(fb))
        w = _fastest(loop.poles())
        w = max(w, _fastest(np.linalg.eigvals(lin[0])))
    else:
        w = 100.0
    return min(0.05 / max(w, 1e-9), t_end / 2000)


def substeps_per_sample(lin, fw, fb, T: float) -> int:
    """RK4 steps per sample: 0.02 of the fastest plant or block time constant each."""
    w = _fastest(np.linalg.eigvals(lin[0])) if lin is not None else 100.0
    for blk in (fw, fb):
        if blk is not None and blk[0].shape[-1]:
            w = max(w, _fastest(np.linalg.eigvals(blk[0])))
    return max(1, int(math.ceil(w * T / 0.02)))
