"""The numeric plan of a model text: a parameter edit re-evaluates formulas, never sympy (issue 17).

What the plant of a spec costs in sympy depends on the model's equations only: the equilibrium
solved for ``operating_point.solve`` with the parameters kept symbolic (each root branch), the
Jacobian entries, ``f`` itself and the closed forms shown to a person.  The first design of a model
text (a cold plan) takes the sympy route and, when the formulas reproduce its operating point and
notes at those values to 1e-12, keeps them in ``<cache dir>/structure/plan-<key>.json`` (key: the
SHA-256 of the tool version, the sources of this layer and of the expression parser, and the model
text).  A later design of the same text with other parameter values evaluates the formulas with
the restricted expression parser (:mod:`maglev_design.spec.expr`) and builds the transfer function
from the numeric state space (:func:`~maglev_design.model.linearize.numeric_transfer_function`,
Faddeev-LeVerrier in floats), so sympy is not imported.  The design that writes the plan takes
the plan's numbers too, so a document does not depend on whether the plan was cold or warm.

The plans of the model texts of the shipped specs are also shipped in the package
(``maglev_design/model/precomputed/plan-<key>.json``, the same key and format, written by ``python
-m maglev_design.precompute``; a test regenerates them and compares the bytes, so an edit of the
sources above or a version bump that changes the key fails it until they are regenerated).  They
are read first, then the cache directory, then the sympy route builds one; ``MAGLEV_PRECOMPUTED=0``
ignores the shipped ones.  So the first design of a shipped spec needs no sympy either.

Anything the plan cannot express or decide -- a branch that does not evaluate to a finite real
number at the new values, two coinciding roots, no root inside the bounds, an ``f`` that does not
vanish at a root, a Jacobian entry that is not finite -- returns ``None`` and the caller takes the
sympy route unchanged, so every error message and every fallback (``nsolve``) stays that route's.

SECURITY: an entry holds expression strings; each is parsed by the restricted parser (names
limited to the model's parameters and signals) and evaluated by it.  Nothing read back is passed
to ``eval``/``exec``, imported or unpickled; an entry of any other shape is a miss.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

from maglev_design import __version__
from maglev_design.errors import ExpressionError, ModelError
from maglev_design.model.equilibrium import (
    Equilibrium,
    _bounds,
    _fixed_values,
    _within,
    solve_budget,
)
from maglev_design.model.structure_cache import (
    _NAME,
    PRECOMPUTED,
    cache_dir,
    precomputed_enabled,
)
from maglev_design.spec.expr import parse_expression

_HERE = Path(__file__).resolve().parent
_SOURCES = (
    _HERE / "plan.py",
    _HERE / "equilibrium.py",
    _HERE / "linearize.py",
    _HERE / "nonlinear.py",
    _HERE / "structure_cache.py",
    _HERE.parent / "spec" / "expr.py",
)
_KEYS = {"entries", "branches", "f", "terms", "jacobian"}
#: seconds the symbolic (parameters kept symbolic) equilibrium solve may take on a cold plan
_SOLVE_SECONDS = 5.0


def _model_text(spec) -> dict:
    model, op = spec.model, spec.operating_point
    return {
        "constants": [p.name for p in spec.parameters] + [d.name for d in spec.derived],
        "states": [s.name for s in model.states],
        "inputs": [s.name for s in model.inputs],
        "outputs": [[o.name, o.equation.text] for o in model.outputs],
        "expressions": [[n, e.text] for n, e in model.expressions],
        "dynamics": [[n, e.text] for n, e in model.dynamics],
        "solve": list(op.solve),
        "fixed": [n for n, _ in op.fixed],
    }


def plan_path(spec) -> Path:
    """Where the plan of this spec's model text lives (the key covers tool, code and text)."""
    return cache_dir() / "structure" / plan_name(spec)


def plan_name(spec) -> str:
    """``plan-<key>.json``: the file name of this model text's plan (in the cache directory and
    among the shipped ones)."""
    h = hashlib.sha256(__version__.encode())
    for path in _SOURCES:
        h.update(hashlib.sha256(path.read_bytes()).digest())
    h.update(json.dumps(_model_text(spec), sort_keys=True).encode())
    # the solve budget too: under another MAGLEV_SOLVE_SECONDS the sympy route may not finish
    # (then its answer is nsolve's, with a note), so a plan solved within one budget is not reused
    h.update(repr(solve_budget()).encode())
    return f"plan-{h.hexdigest()}.json"


def _names(spec) -> set[str]:
    model = spec.model
    return set(_model_text(spec)["constants"]) | {s.name for s in model.states + model.inputs}


def _parsed(text: object, allowed: set[str]):
    """The restricted parser's tree of a stored string, or ``None`` (then the entry is a miss)."""
    if not isinstance(text, str):
        return None
    try:
        expr = parse_expression(text)
    except ExpressionError:
        return None
    return expr if expr.symbols <= allowed else None


def _parse_plan(value: object, spec) -> dict | None:
    """The plan's expressions parsed, or ``None`` for anything not exactly a plan of this model."""
    if not isinstance(value, dict) or set(value) != _KEYS:
        return None
    model, allowed = spec.model, _names(spec)
    entries, branches = value["entries"], value["branches"]
    if not isinstance(entries, dict) or not all(
        isinstance(k, str) and _NAME.fullmatch(k) and isinstance(v, str) and len(v) < 100_000
        for k, v in entries.items()
    ):
        return None
    solve = list(spec.operating_point.solve)
    if not isinstance(branches, list) or not branches:
        return None
    if not all(isinstance(b, dict) and sorted(b) == sorted(solve) for b in branches):
        return None
    parsed = {"entries": dict(entries), "branches": [], "f": [], "terms": [], "jacobian": []}
    for b in branches:
        parsed["branches"].append({n: _parsed(b[n], allowed) for n in b})
    n = len(model.states)
    f, terms = value["f"], value["terms"]
    if not (isinstance(f, list) and isinstance(terms, list) and len(f) == len(terms) == n):
        return None
    parsed["f"] = [_parsed(t, allowed) for t in f]
    if not all(isinstance(t, list) for t in terms):
        return None
    parsed["terms"] = [[_parsed(x, allowed) for x in t] for t in terms]
    shapes = ((n, n), (n, len(model.inputs)), (len(model.outputs), n))
    shapes += ((len(model.outputs), len(model.inputs)),)
    jac = value["jacobian"]
    if not isinstance(jac, list) or len(jac) != 4:
        return None
    for M, (rows, cols) in zip(jac, shapes, strict=True):
        if not (isinstance(M, list) and len(M) == rows and all(isinstance(r, list) for r in M)):
            return None
        if not all(len(r) == cols for r in M):
            return None
        parsed["jacobian"].append([[_parsed(x, allowed) for x in r] for r in M])
    flat = [e for b in parsed["branches"] for e in b.values()] + parsed["f"]
    flat += [x for t in parsed["terms"] for x in t]
    flat += [x for M in parsed["jacobian"] for r in M for x in r]
    return parsed if all(e is not None for e in flat) else None


def load_plan(spec) -> dict | None:
    """The parsed plan of this spec's model text, or ``None`` (a miss: the plan is cold)."""
    if spec.model is None or spec.operating_point is None:
        return None
    name = plan_name(spec)
    places = [PRECOMPUTED] if precomputed_enabled() else []
    for place in [*places, cache_dir() / "structure"]:  # shipped first, then the cache
        try:
            value = json.loads((place / name).read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            continue
        parsed = _parse_plan(value, spec)
        if parsed is not None:
            return parsed
    return None


def _number(expr, env: dict) -> float:
    value = expr.evaluate(env)
    if not isinstance(value, float) or not math.isfinite(value):
        raise ExpressionError("not a finite real number")
    return value


def plan_equilibrium(plan: dict, spec, values: dict) -> Equilibrium | None:
    """The operating point from the plan's root branches, or ``None`` when it cannot decide."""
    model, op = spec.model, spec.operating_point
    try:
        fixed = _fixed_values(op, values, spec.file, spec.line)
        bounds = _bounds(model, values, spec.file, spec.line)
        env = {**values, **fixed}
        roots = [{n: _number(e, env) for n, e in b.items()} for b in plan["branches"]]
    except (ModelError, ValueError):
        return None
    if any(not _residual_ok(plan, {**env, **r}) for r in roots) or _coinciding(roots):
        return None
    feasible = [r for r in roots if all(_within(bounds.get(n), v) for n, v in r.items())]
    if not feasible:
        return None
    notes = []
    if len(roots) > 1:
        chosen = ", ".join(f"{k} = {v:.6g}" for k, v in feasible[0].items())
        notes.append(
            f"{len(roots)} equilibria found, {len(feasible)} inside the bounds; using {chosen}"
        )
    point = {**fixed, **feasible[0]}
    names = [s.name for s in model.states + model.inputs]
    if set(point) != set(names):
        return None
    return Equilibrium({n: point[n] for n in names}, tuple(op.solve), tuple(notes))


def _residual_ok(plan: dict, env: dict) -> bool:
    """Every ``f`` vanishes at the point, relative to its largest term (tighter than the sympy
    route's 1e-9, so a borderline point goes to that route and its messages)."""
    try:
        for f, terms in zip(plan["f"], plan["terms"], strict=True):
            scale = max((abs(_number(t, env)) for t in terms), default=0.0)
            if abs(_number(f, env)) > 1e-10 * max(1.0, scale):
                return False
    except ValueError:
        return False
    return True


def _coinciding(roots: list[dict]) -> bool:
    for i, a in enumerate(roots):
        for b in roots[:i]:
            if all(abs(a[k] - b[k]) <= 1e-9 * max(1.0, abs(a[k])) for k in a):
                return True
    return False


def plan_matrices(plan: dict, env: dict) -> list[list[list[float]]] | None:
    """A, B, C, D evaluated at the point, or ``None`` when an entry is not a finite real."""
    try:
        return [[[_number(e, env) for e in r] for r in M] for M in plan["jacobian"]]
    except ValueError:
        return None
