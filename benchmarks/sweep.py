"""Points per second of the vectorised sweep against a plain python-control loop over the same grid.

    python benchmarks/sweep.py [--spec specs/ei_levitator.yaml] [--design analog_outer]
                               [--over M=1kg..30kg:40 --over Y0=2mm..5mm:10] [--baseline-points 60]

Both sides compute, per grid point, the linear plant at its own equilibrium, the closed-loop poles
(stability, damping), the gain/phase margins and the step figures of the design's fixed controller:

* vectorised: :func:`maglev_design.sim.sweep.sweep_chunk` (batched Gauss-Newton equilibrium,
  the Jacobians of the numeric plan, ``numpy.linalg.eigvals`` of the stacked closed-loop
  matrices, batched frequency and step responses);
* baseline: per point ``PlantBuilder.at`` (sympy equilibrium and Jacobians), then python-control
  ``ss``/``feedback``/``poles``/``stability_margins``/``step_info`` on the loop.

The baseline runs on the first ``--baseline-points`` points of the grid (it is slow) and is scaled
to points per second; the ratio printed is vectorised/baseline.  A second ratio leaves the
linearisation out of both (python-control on ready linear models vs the batched loop figures).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "specs" / "inteco_mls.yaml"))
    ap.add_argument("--design", default="state_feedback")
    ap.add_argument("--over", action="append", default=None)
    ap.add_argument("--baseline-points", type=int, default=40)
    args = ap.parse_args()
    over = args.over or (
        ["m=30g..60g:40", "x10=5mm..11mm:25"]
        if "inteco" in args.spec
        else ["M=1kg..30kg:40", "Y0=2mm..5mm:25"]
    )

    import control

    from maglev_design.model.plant import PlantBuilder
    from maglev_design.pipeline import run
    from maglev_design.sim.closed_loop import law_of, loop_structure
    from maglev_design.sim.law import linear_loop, series
    from maglev_design.sim.sweep import (
        GridLinearizer,
        evaluate,
        grid_points,
        parse_axis,
        sweep_chunk,
    )
    from maglev_design.spec.load import load_spec

    spec = load_spec(args.spec)
    dr = run(spec, (args.design,))
    axes = [parse_axis(o, spec) for o in over]
    pts = grid_points(axes)
    total = next(iter(pts.values())).size
    fwd, fbk, _ = loop_structure(spec, args.design)
    lin = GridLinearizer(spec, nominal=dr.nominal.equilibrium.values)
    law = law_of(dr, args.design, lin.plant.n)

    # -- vectorised -------------------------------------------------------------------------------
    sweep_chunk(
        lin, law, {k: v[:8] for k, v in pts.items()}, forward=fwd, feedback=fbk, horizon=2.0
    )  # warm-up
    t0 = time.perf_counter()
    res = sweep_chunk(lin, law, pts, forward=fwd, feedback=fbk, horizon=2.0)
    t_vec = time.perf_counter() - t0
    size = total
    valid, x0, u0, A, B, C, D, vals = lin.linearize(pts, size)
    t0 = time.perf_counter()
    fw = None
    evaluate(
        law,
        np.where(valid[:, None, None], A, -np.eye(A.shape[-1])),
        B,
        C,
        *(_blocks(spec, fwd, fbk, vals, size)),
        horizon=2.0,
    )
    t_vec_loop = time.perf_counter() - t0
    del fw

    # -- baseline: python-control, point by point ------------------------------------------------
    builder = PlantBuilder(spec)
    nb = min(args.baseline_points, total)
    names = [a.name for a in axes]
    t_lin = t_ctl = 0.0
    stable_base = []
    for i in range(nb):
        t0 = time.perf_counter()
        pt = builder.at({k: float(pts[k][i]) for k in names})
        t1 = time.perf_counter()
        Ap, Bp, Cp, _ = pt.linear.ss.arrays()
        fwb = series([pt.blocks[b] for b in fwd]) if fwd else None
        fbb = series([pt.blocks[b] for b in fbk]) if fbk else None
        loop = linear_loop(
            law, Ap[None], Bp[None], Cp[None], fwb, fbb
        )  # the same loop, as matrices
        dt = law.dt or 0
        cl = control.ss(loop.A[0], loop.Br[0], loop.C[0], 0, dt)
        ol = control.ss(loop.Aol[0], loop.Bol[0], -loop.Col[0], 0, dt)
        poles = control.poles(cl)
        stable = bool(np.all(np.abs(poles) < 1)) if dt else bool(np.all(poles.real < 0))
        stable_base.append(stable)
        control.stability_margins(ol)
        if stable:
            control.step_info(cl, T=np.linspace(0, 2.0, 1501) if not dt else None)
        t_ctl += time.perf_counter() - t1
        t_lin += t1 - t0
    base_rate = nb / (t_lin + t_ctl)
    base_loop_rate = nb / t_ctl
    vec_rate = total / t_vec
    vec_loop_rate = total / t_vec_loop
    agree = np.array_equal(np.array(stable_base), res["stable"][:nb])
    print(
        f"spec {spec.name}, design {args.design}, grid {' x '.join(str(a.values.size) for a in axes)} = {total} points"
    )
    print(f"vectorised sweep:        {vec_rate:10.0f} points/s ({t_vec:.3f} s for {total} points)")
    print(
        f"python-control loop:     {base_rate:10.1f} points/s ({nb} points, linearisation {t_lin:.2f} s, "
        f"control {t_ctl:.2f} s)"
    )
    print(f"ratio (whole per-point work):      {vec_rate / base_rate:8.0f}x")
    print(
        f"ratio (loop figures only):         {vec_loop_rate / base_loop_rate:8.0f}x "
        f"({vec_loop_rate:.0f} vs {base_loop_rate:.1f} points/s)"
    )
    print(f"stability agrees on the {nb} baseline points: {agree}")


def _blocks(spec, fwd, fbk, vals, size):
    from maglev_design.sim.sweep import block_mats

    return block_mats(spec, fwd, vals, size), block_mats(spec, fbk, vals, size)


if __name__ == "__main__":
    main()
