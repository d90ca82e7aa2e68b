"""The sweep's sympy-free plant and its forked workers (issue 17, build item 3).

Second routes:

* the numeric plan's trees compiled for numpy (:mod:`maglev_design.sim.arrays`) against the
  restricted parser's own scalar evaluator (``Expression.evaluate``, :mod:`math`), point by point;
* the plan-backed :class:`~maglev_design.sim.plant.NonlinearPlant` against the same plant built
  by ``sympy.lambdify`` of the symbolic model (``plan=False``, the route before the plan);
* ``-j 2``/``-j 3`` against one process, every figure compared with ``array_equal`` (the chunks
  are the same, only the process that computes each one changes).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maglev_design.model.plant import PlantBuilder
from maglev_design.sim import sweep
from maglev_design.sim.arrays import compile_tree
from maglev_design.sim.grid import GridLinearizer
from maglev_design.sim.plant import NonlinearPlant
from maglev_design.spec.expr import parse_expression
from maglev_design.spec.load import load_spec

ROOT = Path(__file__).resolve().parent.parent
SPECS = ["specs/inteco_mls.yaml", "specs/ei_levitator.yaml", "docs/examples/simple_levitator.yaml"]
FIELDS = [
    "valid",
    "stable",
    "poles",
    "dominant",
    "damping",
    "phase_margin",
    "gain_margin_up",
    "gain_margin_down",
    "overshoot",
    "settling_time",
    "final_value",
]


@pytest.mark.parametrize(
    "text",
    [
        "x3**2*(Femp1/Femp2)*exp(-x1/Femp2)",
        "-Femp1*x3**2*exp(-x1/Femp2)/(Femp2*m) + g",
        "(ki*u + ci - x3)/((fip1/fip2)*exp(-x1/fip2))",
        "sqrt(abs(x1))*cos(u) - tan(x3)/tanh(2 + x1) + log(3 + sin(u))",
        "max(x1, u, 0.5) - min(x3, 2)**2 + 2**-1 + pi*x1**(-2)",
        "-(x1 - u)**3/4 + 1.5e-3*x3**0.5",
    ],
)
def test_compiled_tree_matches_the_scalar_evaluator(text):
    rng = np.random.default_rng(len(text))
    names = ("x1", "x3", "u", "m", "g", "Femp1", "Femp2", "fip1", "fip2", "ki", "ci")
    env = {k: rng.uniform(0.2, 3.0, 50) for k in names}
    expr = parse_expression(text)
    got = np.broadcast_to(compile_tree(expr.tree)(env), (50,))
    want = [expr.evaluate({k: float(v[i]) for k, v in env.items()}) for i in range(50)]
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=0)


@pytest.fixture(scope="module")
def plans_dir(tmp_path_factory):
    """A cache of its own where each spec's plan is written by a first design (cold -> warm)."""
    path = tmp_path_factory.mktemp("plans")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MAGLEV_CACHE_DIR", str(path))
        for spec in SPECS:
            PlantBuilder(load_spec(ROOT / spec)).at()
    return path


@pytest.fixture
def warm_plans(plans_dir, monkeypatch):
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(plans_dir))


@pytest.mark.parametrize("path", SPECS)
def test_the_planned_plant_is_the_lambdified_one(warm_plans, path):
    """f and A, B, C, D at 40 points around the equilibrium: the plan's trees against lambdify."""
    spec = load_spec(ROOT / path)
    planned, lambdified = NonlinearPlant(spec), NonlinearPlant(spec, plan=False)
    assert (planned.route, lambdified.route) == ("plan", "sympy")
    eq = PlantBuilder(spec).at().equilibrium.values
    rng = np.random.default_rng(7)

    def near(v):
        return v * rng.uniform(0.8, 1.2, 40) + rng.normal(0, 1e-3, 40)

    x = np.array([near(eq[s]) for s in planned.states])
    u = np.array([near(eq[s]) for s in planned.inputs])
    values = spec.values()
    params = [near(values[k]) for k in planned.parameter_names]
    np.testing.assert_allclose(planned.f(x, u, params), lambdified.f(x, u, params), rtol=1e-13)
    for a, b in zip(
        planned.jacobians(x, u, params), lambdified.jacobians(x, u, params), strict=True
    ):
        assert a.shape == b.shape == (40, *a.shape[1:])
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=0)


def test_the_grid_linearizer_gives_the_lambdified_routes_numbers(warm_plans):
    """Validity, equilibrium and Jacobians over a grid crossing the 16 mm bound, both plants."""
    spec = load_spec(ROOT / "specs/inteco_mls.yaml")
    pts = sweep.grid_points(
        [sweep.parse_axis("m=30g..90g:4", spec), sweep.parse_axis("x10=2mm..25mm:6", spec)]
    )
    got = GridLinearizer(spec).linearize(pts, 24)
    want = GridLinearizer(spec, NonlinearPlant(spec, plan=False)).linearize(pts, 24)
    assert got[0].tolist() == want[0].tolist() and 0 < got[0].sum() < 24
    for a, b in zip(got[1:7], want[1:7], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)


SWEEP_SCRIPT = """
import sys
from maglev_design.cli.simulate import load_checked
from maglev_design.pipeline import run
from maglev_design.sim.sweep import parse_axis, run_sweep
spec = load_checked("specs/inteco_mls.yaml", (sys.argv[1],), ("state_feedback",))
res = run_sweep(run(spec, ("state_feedback",)), "state_feedback",
                [parse_axis("m=40g..50g:3", spec)], jobs=int(sys.argv[2]), chunk=1)
print(int(res.stable.sum()), "sympy" in sys.modules)
"""


def test_a_sweep_after_a_parameter_edit_does_not_import_sympy(tmp_path):
    """Structural (not timed): once the plan is warm, neither the design nor the sweep's plant
    (nor its forked workers) import sympy."""
    # the shipped plans off: the first run is cold (its plant's output no longer imports sympy,
    # so with a shipped plan neither run would)
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(tmp_path), "MAGLEV_PRECOMPUTED": "0"}
    out = []
    for edit, jobs in (("g=9.78", "1"), ("g=9.7802", "2")):
        run = subprocess.run(
            [sys.executable, "-c", SWEEP_SCRIPT, edit, jobs],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        out.append(run.stdout.split())
    assert out == [["3", "True"], ["3", "False"]]  # the first design wrote the plan


@pytest.fixture(scope="module")
def mls():
    from maglev_design.pipeline import run

    dr = run(load_spec(ROOT / "specs/inteco_mls.yaml"), ("state_feedback",))
    axes = [sweep.parse_axis("m=30g..60g:4", dr.spec), sweep.parse_axis("x10=5mm..17mm:5", dr.spec)]
    return dr, axes, sweep.run_sweep(dr, "state_feedback", axes, chunk=3)


def _same(a, b):
    for k in FIELDS:
        assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k


@pytest.mark.parametrize("jobs", [2, 3])
def test_forked_jobs_give_one_process_numbers_to_the_bit(mls, jobs):
    dr, axes, one = mls
    assert 0 < one.valid.sum() < one.size  # x10 beyond 16 mm: no equilibrium inside the bounds
    seen = []
    res = sweep.run_sweep(
        dr, "state_feedback", axes, chunk=3, jobs=jobs, progress=lambda d, t: seen.append((d, t))
    )
    _same(res, one)
    assert seen[-1] == (20, 20) and all(d <= t for d, t in seen)


def _dies_after_taking_one(work, chunks, horizon, shared, send):
    with shared.lock:
        shared.taken.value += 1  # the chunk is taken, never delivered
    os._exit(1)


def test_a_child_that_dies_leaves_its_chunks_to_the_parent(mls, monkeypatch):
    dr, axes, one = mls
    monkeypatch.setattr(sweep, "_child_share", _dies_after_taking_one)
    _same(sweep.run_sweep(dr, "state_feedback", axes, chunk=3, jobs=2), one)


def test_a_chunk_that_fails_in_a_child_is_computed_again_here(mls, monkeypatch):
    dr, axes, one = mls
    parent, real = os.getpid(), sweep._chunk_of

    def fails_in_a_child(work, points, horizon):
        if os.getpid() != parent:
            raise ValueError("a child's failure")
        return real(work, points, horizon)

    monkeypatch.setattr(sweep, "_chunk_of", fails_in_a_child)
    _same(sweep.run_sweep(dr, "state_feedback", axes, chunk=3, jobs=2), one)
