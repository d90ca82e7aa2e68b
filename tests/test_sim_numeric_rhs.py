"""The simulator's numeric right-hand side against the sympy-lambdified one (issue 17).

Second route: :func:`maglev_design.sim.rhs.sympy_run`, the closed loop built as one sympy
expression from the symbolic model (``plant.expressions``, the law's and blocks' matrices) and
lambdified, which is how every simulation ran before the numeric route existed.  Both are
evaluated at random states (1e-12 relative), and whole simulations of the shipped designs are
run by both (trajectories within 1e-9 of each signal's excursion: the two routes round in a
different order, and the loops integrate that noise, so the deviations carry it, not the 8 mm).
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from sim_common import EI, MLS, ROOT, ei_run, mls_plant, mls_run

from maglev_design.lti import TransferFunction
from maglev_design.sim import closed_loop as CL
from maglev_design.sim import integrate
from maglev_design.sim import rhs as R
from maglev_design.sim.plant import NonlinearPlant, operating_points

SIMPLE = ROOT / "docs" / "examples" / "simple_levitator.yaml"


@functools.cache
def simple_run():
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec

    return run(load_spec(SIMPLE))


@functools.cache
def mls_all():
    """The MLS designs of the shared run and the continuous PID."""
    from maglev_design.pipeline import run

    return run(mls_run().spec, ("pd", "pid", "pid_z", "state_feedback"))


RUNS = {"mls": mls_all, "ei": ei_run, "simple": simple_run}


def _setup(run, name, implementation=None, cases=False):
    """What :func:`~maglev_design.sim.closed_loop.simulate_design` hands the integrator."""
    plant = NonlinearPlant(run.spec)
    assert plant.plan is not None  # the shipped or cached plan: the numeric route applies
    points, _ = CL._simulated_points(run, cases)
    ops = operating_points(plant, points)
    law = CL._law_for_reference(run, name, plant.n, implementation=implementation)[0]
    lin = CL._linear_plants(points)
    kw = CL._loop_blocks(run.spec, name, points)
    return plant, ops, law, lin, CL._chain(kw["forward"]), CL._chain(kw["feedback"])


def _close(a, b, scale, rel):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    assert np.all(np.abs(a - b) <= rel * np.maximum(scale, np.abs(b))), (a, b)


RHS_CASES = [
    ("mls", "pd", None),  # continuous PD: exact dy/dt, reference prefilter
    ("mls", "pid", None),  # continuous PID: a law state
    ("mls", "pid", "tustin"),  # sampled
    ("mls", "pid_z", None),
    ("mls", "state_feedback", None),
    ("ei", "analog_inner", None),  # forward block
    ("ei", "analog_outer", None),  # forward and feedback blocks, a cascade law
    ("ei", "digital_outer", None),
    ("simple", "pid", None),
    ("simple", "state_feedback", None),
]


@pytest.mark.parametrize("which, name, implementation", RHS_CASES)
@pytest.mark.parametrize("linear", [False, True])
def test_the_numeric_rhs_is_the_lambdified_one(which, name, implementation, linear):
    plant, ops, law, lin, fw, fb = _setup(RUNS[which](), name, implementation, cases=True)
    rng = np.random.default_rng(17)
    nf, nb = (blk[0].shape[-1] if blk is not None else 0 for blk in (fw, fb))
    nc = law.A.shape[0] if law.dt is None else 0
    for b in range(ops.size):  # every parameter case: its own values folded in
        kw = {"linear": linear, "lin": lin, "wf": 777.0}
        got = R.compile_run(plant, ops, b, law, fw, fb, route="numeric", **kw)
        want = R.sympy_run(plant, ops, b, law, fw, fb, **kw)
        assert got is not None
        x0, y0 = ops.x0[:, b], float(ops.y0[0, b])
        rows = []
        for _ in range(40):
            x = x0 * (1 + 0.2 * rng.normal(size=x0.size)) + 1e-3 * rng.normal(size=x0.size)
            extra = rng.normal(size=nf + nb + nc) * 1e-2
            z = [*x, *extra] + ([y0 * (1 + 0.01 * rng.normal())] if law.dt is None else [])
            p = y0 * (1 + 0.02 * rng.normal()) if law.dt is None else 0.05 * rng.normal()
            rows.append([*got[0](*z, p), *got[1](*z, p), *(got[2](*z) if got[2] else ())])
            rows[-1] += [*want[0](*z, p), *want[1](*z, p), *(want[2](*z) if want[2] else ())]
        rows = np.asarray(rows, dtype=float)
        a, w = np.split(rows, 2, axis=1)
        # 1e-12 of each quantity's size over the samples: a law output that is a difference
        # of large terms (PD on a random reference rate) is compared with the terms' size
        _close(a, w, np.max(np.abs(w), axis=0), 1e-12)


@pytest.mark.parametrize("which, name, implementation", [c for c in RHS_CASES if c[2] or c[1]])
def test_the_numeric_sampled_law_is_the_lambdified_one(which, name, implementation):
    law = _setup(RUNS[which](), name, implementation)[2]
    if law.dt is None:
        law = dataclasses.replace(law, dt=1e-3)  # any law's matrices, stepped
    got, want = R.compile_sampled_law(law), R.sympy_sampled_law(law)
    rng = np.random.default_rng(3)
    for _ in range(50):
        args = rng.normal(size=law.A.shape[0] + 2 + law.n_states)
        _close(got(*args), want(*args), 0.0, 1e-12)


def _both_routes(monkeypatch, call):
    """``call()`` with the numeric route, then with the sympy route forced."""
    out = [call()]
    monkeypatch.setattr(integrate, "compile_run", functools.partial(R.compile_run, route="sympy"))
    monkeypatch.setattr(integrate, "compile_sampled_law", R.sympy_sampled_law)
    out.append(call())
    monkeypatch.undo()
    return out


def _same_trajectory(a, b):
    assert a.t.tolist() == b.t.tolist() and a.left == b.left
    assert a.saturated.tolist() == b.saturated.tolist()
    for f in ("x", "u", "v", "y", "r"):
        X, Y = getattr(a, f), getattr(b, f)
        assert X.shape == Y.shape and np.array_equal(np.isnan(X), np.isnan(Y)), f
        excursion = np.nanmax(np.abs(Y - Y[:1]), axis=0, keepdims=True)
        assert np.all(np.nan_to_num(np.abs(X - Y)) <= 1e-9 * excursion + 1e-300), f


SIM_CASES = [
    ("mls", "pd", {"t_end": 1.0}),
    ("mls", "pid", {"t_end": 1.0, "cases": True}),
    ("mls", "pid_z", {"t_end": 0.3, "delay": 0.5e-3}),
    ("mls", "state_feedback", {"t_end": 0.4, "reference": "x10 + 1mm*step(0.01s)"}),  # limits
    ("mls", "pd", {"implementation": "backward_euler", "t_end": 1.5}),  # leaves the valid range
    ("ei", "analog_outer", {"t_end": 0.2}),
    ("ei", "digital_outer", {"t_end": 0.1}),
    ("simple", "pid", {"t_end": 0.5, "cases": True}),
    ("simple", "state_feedback", {"t_end": 0.5}),
]


@pytest.mark.parametrize("which, name, options", SIM_CASES)
def test_whole_simulations_agree_with_the_sympy_route(monkeypatch, which, name, options):
    run = RUNS[which]()
    plant = NonlinearPlant(run.spec)
    numeric, symbolic = _both_routes(
        monkeypatch, lambda: CL.simulate_design(run, name, plant=plant, **options)
    )
    assert numeric.reference.text == symbolic.reference.text and numeric.notes == symbolic.notes
    for a, b in ((numeric.nonlinear, symbolic.nonlinear), (numeric.linear, symbolic.linear)):
        _same_trajectory(a, b)
    for a, b in zip(numeric.summary + numeric.linear_summary, symbolic.summary + symbolic.linear_summary, strict=True):  # fmt: skip
        assert a.checks.limit_hits == b.checks.limit_hits
        assert a.checks.left_valid_range == b.checks.left_valid_range
        assert (a.figures is None) == (b.figures is None)
        for f in ("overshoot", "settling_time", "steady_state_error", "peak", "final") * bool(
            a.figures
        ):
            x, y = getattr(a.figures, f), getattr(b.figures, f)
            assert (x is None and y is None) or x == pytest.approx(y, rel=1e-6, abs=1e-12), f
    if options.get("reference"):  # the case that hits the input limits does hit them
        assert numeric.summary[0].checks.limit_hits >= 1
    if options.get("implementation"):
        assert numeric.summary[0].checks.left_valid_range is not None


def test_a_destabilised_loop_diverges_alike(monkeypatch):
    run = mls_run()
    pd = run.designs["pd"]
    weak = dataclasses.replace(
        pd, controller=TransferFunction(np.asarray(pd.controller.num) * 0.04, pd.controller.den)
    )
    broken = dataclasses.replace(run, designs={**run.designs, "pd": weak})
    numeric, symbolic = _both_routes(
        monkeypatch,
        lambda: CL.simulate_design(
            broken, "pd", reference="x10 + 0.01mm*step(0)", t_end=0.5, plant=mls_plant()
        ),
    )
    _same_trajectory(numeric.nonlinear, symbolic.nonlinear)
    assert numeric.summary[0].checks.left_valid_range == symbolic.summary[0].checks.left_valid_range


def test_without_a_plan_the_sympy_route_runs():
    run = mls_run()
    plant = NonlinearPlant(run.spec, plan=False)
    assert plant.plan is None
    _, ops, law, lin, fw, fb = _setup(run, "pd")
    kw = {"linear": False, "lin": lin, "wf": 1.0}
    assert R.compile_run(plant, ops, 0, law, fw, fb, route="numeric", **kw) is None
    assert R.compile_run(plant, ops, 0, law, fw, fb, **kw) is not None  # the sympy route
    sim = CL.simulate_design(run, "pd", t_end=0.2, plant=plant)
    assert sim.summary[0].checks.finite and sim.summary[0].checks.left_valid_range is None


SCRIPT = """
import sys
from maglev_design.cli.app import main
sys.argv = ["maglev", "simulate", sys.argv[1], "-d", sys.argv[2], "--t-end", "1 s", "--json",
            "--set", sys.argv[3]]
try:
    main()
except SystemExit as exc:  # 1: the run's verdict (not settled in 1 s), not an error
    assert exc.code in (None, 0, 1), exc.code
print("SYMPY", "sympy" in sys.modules)
"""


@pytest.mark.parametrize(
    "path, name, edit",
    [(MLS, "pd", "g=9.7801"), (MLS, "pid_z", "g=9.7802"), (EI, "analog_outer", "M=27 kg")],
)
def test_a_simulation_after_an_edit_does_not_import_sympy(tmp_path, path, name, edit):
    """Structural (not timed): with the shipped plans, neither the design nor the simulation of
    an edited shipped spec imports sympy."""
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(tmp_path)}
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(path), name, edit],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    *doc, last = done.stdout.strip().splitlines()
    assert last == "SYMPY False", done.stderr
    assert name in json.loads("\n".join(doc))["simulations"]


_GENERATED = re.compile(r"^(?:[zdwbeac]\d+|y|dev|ym|rate|v|du|raw|u|r|vh|h|h2|h6|p0|pm|p1)$")


@pytest.mark.parametrize("which, name", [("mls", "pd"), ("mls", "pid_z"), ("ei", "analog_outer")])
def test_the_generated_source_holds_no_spec_text(monkeypatch, which, name):
    """The right-hand side is Python source written from the trees: every name in it is a
    generated variable or one of the namespace's functions, every constant a number."""
    from maglev_design.sim import numeric_rhs
    from maglev_design.sim.arrays import SCALAR_NAMESPACE, compile_source

    sources = []
    monkeypatch.setattr(
        numeric_rhs,
        "compile_source",
        lambda src, names: sources.append(src) or compile_source(src, names),
    )
    plant, ops, law, lin, fw, fb = _setup(RUNS[which](), name)
    for linear in (False, True):
        assert numeric_rhs.numeric_run(plant, ops, 0, law, fw, fb, linear=linear, lin=lin, wf=9.0)
    spec_names = set(plant.parameter_names) | set(plant.states) | set(plant.inputs)
    for src in sources:
        tree = ast.parse(src)
        for node in ast.walk(tree):
            assert not isinstance(node, (ast.Attribute, ast.Subscript, ast.Import, ast.ImportFrom))
            if isinstance(node, ast.Constant):
                assert type(node.value) in (int, float), node.value
            if isinstance(node, ast.Call):
                assert node.func.id in SCALAR_NAMESPACE or node.func.id == "rhs"
            if isinstance(node, ast.Name):
                assert _GENERATED.match(node.id) or node.id in SCALAR_NAMESPACE or node.id == "rhs"
                assert node.id not in spec_names - {"u", "v", "r"}, node.id


def test_a_spec_name_never_reaches_the_source():
    from maglev_design.sim.arrays import scalar_source
    from maglev_design.spec.expr import parse_expression

    tree = parse_expression("exec*2 + open/k - sqrt(x)").tree
    assert scalar_source(tree, {"exec": "z0", "open": "z1", "x": "z2"}, {"k": 4.0}) == (
        "(((z0 * 2) + (z1 / 4.0)) - _sqrt(z2))"
    )
