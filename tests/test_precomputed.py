"""The structure work shipped in the package (issue 17): plans, closed forms and circuit formulas.

Second route: the sympy route itself, which the generator (``python -m maglev_design.precompute``)
runs with the shipped data switched off (``MAGLEV_PRECOMPUTED=0``) and an empty cache; the shipped
files must be byte for byte what it writes now, and a design with them must give the document of
the sympy route byte for byte, without importing sympy.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from maglev_design.circuits import formulas
from maglev_design.model import plan as P
from maglev_design.model.plant import PlantBuilder
from maglev_design.spec.load import load_spec

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "maglev_design"
SHIPPED = ("model/precomputed", "circuits/precomputed")


def _tree(base: Path) -> dict[str, bytes]:
    return {
        f"{d}/{p.name}": p.read_bytes() for d in SHIPPED for p in sorted((base / d).glob("*.json"))
    }


def test_the_shipped_data_is_what_the_generator_writes_now(tmp_path):
    """Regenerated from the sympy route into a temporary directory: the same files, the same
    bytes.  The keys cover the tool version and the sources the data depend on, so a version bump
    or an edit of those sources fails here until ``python -m maglev_design.precompute`` is run.
    (About 5 s: it designs both shipped specs cold; it is the only guard against stale data.)"""
    env = {k: v for k, v in os.environ.items() if k != "MAGLEV_SOLVE_SECONDS"}
    cmd = [sys.executable, "-m", "maglev_design.precompute", "--out", str(tmp_path)]
    subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, check=True)
    fresh, shipped = _tree(tmp_path), _tree(PACKAGE)
    assert sorted(fresh) == sorted(shipped)
    assert [k for k in fresh if fresh[k] != shipped[k]] == []
    # what it holds: a plan and closed forms per shipped model text, every topology's formulas
    names = sorted(shipped)
    assert sum(n.startswith("model/precomputed/plan-") for n in names) == 2
    assert len(names) == 5
    index = json.loads(shipped["circuits/precomputed/formulas.json"])["entries"]
    from maglev_design.circuits.stages import TOPOLOGIES

    asked = {json.dumps(e["what"].get("circuit")) for e in index.values()}
    for name in TOPOLOGIES:
        topo = TOPOLOGIES[name]
        assert json.dumps(topo._circuit()) in asked, name
        assert json.dumps(topo.with_parts(set(topo.parts))._circuit()) in asked, name


SCRIPT = """
import json, sys
from pathlib import Path
from maglev_design.cli import validate
from maglev_design.cli.design import compute_document
spec = Path(sys.argv[1])
doc = compute_document(spec, (), ())
code = validate.main(spec, ())
print(json.dumps({"sympy": sorted(m for m in sys.modules if m.split(".")[0] == "sympy")[:3],
                  "validate": code, "doc": doc}))
"""


def _cold(tmp_path: Path, spec: str, precomputed: str) -> dict:
    cache = tmp_path / f"cache-{precomputed}"
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(cache), "MAGLEV_PRECOMPUTED": precomputed}
    run = subprocess.run(
        [sys.executable, "-c", SCRIPT, spec],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("spec", ["specs/inteco_mls.yaml", "specs/ei_levitator.yaml"])
def test_a_cold_design_of_a_shipped_spec_imports_no_sympy(tmp_path, spec):
    """Structural (not timed): with every cache empty, the design and ``validate`` of a shipped
    spec read the shipped data and never import sympy; the document is the sympy route's (shipped
    data off), every number to the last bit.  (3-4 s: the sympy route's cold design.)"""
    shipped, derived = _cold(tmp_path, spec, "1"), _cold(tmp_path, spec, "0")
    assert shipped["sympy"] == [] and shipped["validate"] == 0
    assert derived["sympy"] != []  # the second route did take the sympy route
    assert shipped["doc"] == derived["doc"]
    # nothing derived, nothing written beside the design cache
    assert not (tmp_path / "cache-1" / "structure").exists()
    assert not list((tmp_path / "cache-1" / "formulas").glob("*.json"))


def test_a_model_text_not_shipped_takes_the_route_of_today(tmp_path, monkeypatch):
    """docs/examples/simple_levitator.yaml is not shipped: a miss, the sympy route, a plan on
    disk, then that plan on the next build (the shipped files do not shadow it)."""
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    spec = load_spec(ROOT / "docs/examples/simple_levitator.yaml")
    assert not (P.PRECOMPUTED / P.plan_name(spec)).exists()
    assert P.load_plan(spec) is None
    cold = PlantBuilder(spec)
    point = cold.at()
    assert cold._sym is not None  # the sympy route
    assert P.plan_path(spec).exists()
    warm = PlantBuilder(spec)
    assert warm._plan is not None and warm._sym is None
    assert warm.at().equilibrium.values == point.equilibrium.values


def test_a_shipped_plan_is_read_first_and_a_corrupt_one_is_a_miss(tmp_path, monkeypatch):
    """The shipped plan answers before the cache directory; a shipped file that is not a plan of
    this model (not JSON, code, a foreign name) is passed over for the cache and the sympy
    route, with the restricted parser's checks of a cached one."""
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path / "cache"))
    spec = load_spec(ROOT / "specs/inteco_mls.yaml")
    name = P.plan_name(spec)
    good = json.loads((P.PRECOMPUTED / name).read_text())
    assert P.load_plan(spec) is not None and not P.plan_path(spec).exists()
    fake = tmp_path / "shipped"
    fake.mkdir()
    monkeypatch.setattr(P, "PRECOMPUTED", fake)
    for bad in (
        "not json",
        json.dumps({**good, "f": ["__import__('os')"] * 3}),
        json.dumps({**good, "f": ["x2", "g + nosuchname", "x3"]}),
    ):
        (fake / name).write_text(bad)
        assert P.load_plan(spec) is None
        builder = PlantBuilder(spec)
        assert builder.at().equilibrium.values["x1"] == pytest.approx(8e-3)
        assert builder._sym is not None  # the sympy route answered
        P.plan_path(spec).unlink()


@pytest.mark.parametrize(
    "entry",
    [
        {"args": ["R1"], "texts": ["__import__('os').system('false')"], "listed": False},
        {"args": ["R1"], "texts": ["R1.__class__"], "listed": False},
        {"args": ["R1"], "texts": ["R1"], "listed": "no"},
        {"numbers": [["1.0"]]},
        "R1",
    ],
)
def test_a_corrupt_shipped_formula_is_a_miss(tmp_path, monkeypatch, entry):
    """A shipped entry goes through the cache's checks and :class:`Formula`'s parser: anything
    but arithmetic of its arguments is a miss, derived (and kept on disk) as today."""
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path / "cache"))
    what, listed = {"circuit": "test", "formula": "x"}, {"circuit": "test", "formula": "n"}
    index = tmp_path / "formulas.json"
    items = {
        formulas.shipped_key(w): {"what": w, **entry} if isinstance(entry, dict) else entry
        for w in (what, listed)
    }
    index.write_text(json.dumps({"format": 1, "entries": items}))
    monkeypatch.setattr(formulas, "PRECOMPUTED", index)
    formulas._index.cache_clear()
    try:
        derived = []

        def derive():
            derived.append(1)
            return formulas.Formula(("R1",), ("2*R1",))

        assert formulas.cached(what, derive)(3.0) == 6.0 and derived == [1]
        assert formulas.cached_numbers(listed, lambda: [[5.0]]) == [[5.0]]
        good = {"what": what, "args": ["R1"], "texts": ["3*R1"], "listed": False}
        index.write_text(json.dumps({"format": 1, "entries": {formulas.shipped_key(what): good}}))
        formulas._index.cache_clear()
        assert formulas.cached(what, derive)(3.0) == 9.0 and derived == [1]  # shipped first
        other = {**good, "what": {"circuit": "other", "formula": "x"}}  # under the wrong key
        index.write_text(json.dumps({"format": 1, "entries": {formulas.shipped_key(what): other}}))
        formulas._index.cache_clear()
        assert formulas.cached(what, derive)(3.0) == 6.0  # from the disk cache
    finally:
        formulas._index.cache_clear()


def test_the_wheel_carries_the_shipped_data():
    """Every shipped file matches a ``package-data`` pattern of pyproject.toml, so the wheel and
    the sdist carry it (checked by hand with ``pip wheel . --no-deps`` and the sdist's listing)."""
    from fnmatch import fnmatch

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["maglev_design"]
    files = sorted(_tree(PACKAGE))
    assert files and [f for f in files if not any(fnmatch(f, p) for p in patterns)] == []
