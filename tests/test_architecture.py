"""The import rules of docs/architecture.md, checked on the source (ast, no imports executed).

1. The core (spec, model, synthesis, discretize, circuits, identify, sim, pipeline) never imports
   ``cli/`` or ``emit/``.
2. No module imports sympy, python-control, scipy.signal or matplotlib at module level: they are
   imported inside the functions that need them, so ``maglev --help`` and a cached design stay fast.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "maglev_design"
CORE = (
    "spec",
    "model",
    "synthesis",
    "circuits",
    "identify",
    "sim",
    "verify",
    "discretize.py",
    "pipeline.py",
    "tolerance",
    "analysis.py",
    "margins.py",
    "lti.py",
    "formatting.py",
    "errors.py",
    "kinds",
    "laws",
)
HEAVY = ("sympy", "control", "scipy.signal", "matplotlib")


def _modules(*roots: str):
    for root in roots:
        path = PACKAGE / root
        yield from ([path] if path.suffix == ".py" else sorted(path.rglob("*.py")))


def _imports(tree: ast.AST, top_level_only: bool):
    nodes = tree.body if top_level_only else ast.walk(tree)
    for node in nodes:
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


@pytest.mark.parametrize("path", list(_modules(*CORE)), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_core_never_imports_cli_or_emit(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bad = [
        m
        for m in _imports(tree, top_level_only=False)
        if m.startswith(("maglev_design.cli", "maglev_design.emit"))
    ]
    assert bad == [], f"{path.name} imports {bad}"


@pytest.mark.parametrize(
    "path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(PACKAGE))
)
def test_no_heavy_import_at_module_level(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bad = [
        m
        for m in _imports(tree, top_level_only=True)
        if any(m == h or m.startswith(h + ".") for h in HEAVY)
    ]
    assert bad == [], f"{path.name} imports {bad} at module level"


def test_the_rules_would_catch_a_violation(tmp_path):
    """The checks above are not vacuous: they flag a module that breaks each rule."""
    src = "import sympy\nfrom maglev_design.emit.human import render\n"
    tree = ast.parse(src)
    assert list(_imports(tree, True)) == ["sympy", "maglev_design.emit.human"]


# -- the rank table of the layers (docs/architecture.md) -----------------------------------------
#: layer (top-level module or sub-package of maglev_design) -> rank.  A module may import modules
#: of its own rank or lower only; between layers of one rank the imports must not form a cycle.
RANKS = {
    # values: shared types and text, no design knowledge
    "errors": 0,
    "lti": 0,
    "formatting": 0,
    "__version__": 0,  # the package root's constant (defined before any import)
    # frozen laws and what computes on them alone
    "laws": 1,
    "analysis": 1,
    "discretize": 1,
    "margins": 1,  # stability margins of a loop response (issue 15)
    "kinds": 2,  # records of design kinds, topologies, sizing rules: data, no design code
    # what is asked
    "spec": 3,
    "identify": 4,  # fits from the spec's tables; the plant builder uses fitted values
    "model": 5,
    "synthesis": 6,
    "circuits": 7,
    "sim": 7,
    "pipeline": 8,
    "tolerance": 8,  # tolerance studies: runs the pipeline, samples, closes loops (issue 18)
    "verify": 9,  # closed loops, simulations and plot data for emit (planned by issue 12)
    "emit": 10,
    "api": 11,
    "__init__": 11,  # the package root re-exports the API
    "cli": 12,
    "precompute": 12,  # the generator of the shipped structure data (issue 17): designs, derives
    "__main__": 13,
}

#: (importer, imported) module pairs that break the table today, each with its reason.  The list
#: only shrinks: test_known_violations_still_occur fails once an entry is fixed.
KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {}
ROOT = "maglev_design"
ROOT_CONSTANTS = {"__version__"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _resolve(importer: str, is_package: bool, node: ast.AST, modules) -> list[str]:
    """Package modules one import statement (or ``import_module("...")`` call) reaches."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
        return [m for n in names if (m := _longest_module(n, modules))]
    if isinstance(node, ast.Call):
        arg = node.args[0] if node.args else None
        if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
            return [m for m in [_longest_module(arg.value, modules)] if m]
        return []
    assert isinstance(node, ast.ImportFrom)
    base = node.module or ""
    if node.level:
        parts = importer.split(".")
        parts = parts if is_package else parts[:-1]
        parts = parts[: len(parts) - (node.level - 1)]
        base = ".".join(parts + ([node.module] if node.module else []))
    out = []
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        if sub in modules:
            out.append(sub)
        elif base == ROOT and alias.name in ROOT_CONSTANTS:
            out.append(f"{ROOT}.{alias.name}")
        elif m := _longest_module(base, modules):
            out.append(m)
    return out


def _longest_module(name: str, modules) -> str | None:
    parts = name.split(".")
    while parts:
        if ".".join(parts) in modules:
            return ".".join(parts)
        parts = parts[:-1]
    return None


def _is_import_module_call(node: ast.AST) -> bool:
    if not isinstance(node, ast.Call):
        return False
    f = node.func
    return (isinstance(f, ast.Name) and f.id == "import_module") or (
        isinstance(f, ast.Attribute) and f.attr == "import_module"
    )


def _module_edges(name: str, source: str, is_package: bool, modules) -> set[tuple[str, str]]:
    """Every (importer, imported) pair of one module: absolute, relative, function-level."""
    edges = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Import, ast.ImportFrom)) or _is_import_module_call(node):
            for target in _resolve(name, is_package, node, modules):
                if target != name and target.startswith(ROOT):
                    edges.add((name, target))
    return edges


def _edges() -> set[tuple[str, str]]:
    out = set()
    for name, path in MODULES.items():
        text = path.read_text(encoding="utf-8")
        out |= _module_edges(name, text, path.name == "__init__.py", MODULES)
    return out


def _breaks_rank(edge: tuple[str, str]) -> bool:
    return RANKS[_layer(edge[0])] < RANKS[_layer(edge[1])]


def _layer_cycle(edges) -> list[str] | None:
    """One cycle of the layer graph, or None."""
    graph: dict[str, set[str]] = {}
    for a, b in edges:
        if _layer(a) != _layer(b):
            graph.setdefault(_layer(a), set()).add(_layer(b))
    state: dict[str, int] = {}  # 1 on the stack, 2 done

    def visit(node, stack):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt, [*stack, nxt])):
                return cycle
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start, [start])):
            return cycle
    return None


def test_every_layer_has_a_rank():
    missing = sorted({_layer(m) for m in MODULES} - set(RANKS))
    assert missing == [], f"add {missing} to RANKS (and to docs/architecture.md)"


def test_imports_follow_the_rank_table():
    bad = sorted(e for e in _edges() if _breaks_rank(e) and e not in KNOWN_VIOLATIONS)
    lines = [f"{a} (rank {RANKS[_layer(a)]}) imports {b} (rank {RANKS[_layer(b)]})" for a, b in bad]
    assert bad == [], "\n".join(lines)


def test_known_violations_still_occur():
    edges = _edges()
    fixed = sorted(e for e in KNOWN_VIOLATIONS if e not in edges or not _breaks_rank(e))
    assert fixed == [], f"no longer a violation, remove from KNOWN_VIOLATIONS: {fixed}"


def test_no_cycles_between_packages():
    cycle = _layer_cycle(_edges() - set(KNOWN_VIOLATIONS))
    assert cycle is None, " -> ".join(cycle or [])


def test_the_rank_rules_follow_every_kind_of_import():
    """Relative, function-level and import_module imports are resolved; a breach is caught."""
    modules = {
        "maglev_design",
        "maglev_design.spec",
        "maglev_design.spec.load",
        "maglev_design.synthesis",
        "maglev_design.synthesis.lead",
        "maglev_design.synthesis.targets",
        "maglev_design.pipeline",
    }
    src = (
        "from . import targets\n"
        "def f():\n"
        "    from ..spec.load import load_spec\n"
        "    from .. import pipeline, __version__\n"
        "    import maglev_design.spec.load as L\n"
        "    importlib.import_module('maglev_design.spec')\n"
    )
    edges = _module_edges("maglev_design.synthesis.lead", src, False, modules)
    assert {b for _, b in edges} == {
        "maglev_design.synthesis.targets",
        "maglev_design.spec.load",
        "maglev_design.pipeline",
        "maglev_design.__version__",
        "maglev_design.spec",
    }
    assert [b for e in sorted(edges) if _breaks_rank(e) for b in e[1:]] == [
        "maglev_design.pipeline"
    ]
    pkg = _module_edges("maglev_design.spec", "from .load import x\n", True, modules)
    assert pkg == {("maglev_design.spec", "maglev_design.spec.load")}
    assert _layer_cycle({("maglev_design.spec.a", "maglev_design.model.b")}) is None
    cycle = {
        ("maglev_design.laws.a", "maglev_design.analysis"),
        ("maglev_design.analysis", "maglev_design.laws.a"),
    }
    assert _layer_cycle(cycle) in (["analysis", "laws", "analysis"], ["laws", "analysis", "laws"])


def test_docs_show_the_rank_table():
    """docs/architecture.md's rank table lists exactly RANKS."""
    import re

    text = (PACKAGE.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    shown = {}
    for rank, cell in re.findall(r"^\| (\d+) \| ([^|]+) \|", text, flags=re.M):
        names = re.findall(r"`([^`]+)`", cell) + (["__init__"] if "package root" in cell else [])
        shown.update(dict.fromkeys(names, int(rank)))
    assert shown == RANKS
