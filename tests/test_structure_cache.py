"""The structure cache (issue 17): the Jacobians' closed forms, computed once per model text."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from maglev_design.model import plant as plant_module
from maglev_design.model.structure_cache import cache_dir
from maglev_design.spec.load import load_spec

ROOT = Path(__file__).resolve().parent.parent
MLS = ROOT / "specs" / "inteco_mls.yaml"


@pytest.fixture(autouse=True)
def _cold_route(monkeypatch):
    """The disk cache under test: the entries shipped in the package (tests/test_precomputed.py)
    are switched off here, in this process and in the subprocesses it starts."""
    monkeypatch.setenv("MAGLEV_PRECOMPUTED", "0")


def _entries_dir(tmp_path: Path) -> Path:
    return tmp_path / "structure"


def _builder(overrides=()):
    return plant_module.PlantBuilder(load_spec(MLS, overrides))


def test_a_warm_entry_skips_sympy_simplify(monkeypatch, tmp_path):
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    cold = _builder(("x10=7.9 mm",)).symbolic
    assert len(list(_entries_dir(tmp_path).glob("*.json"))) == 1
    # a21 = d(-Fem/m)/dx1 with the ESPE force law Fem = x3^2 (FemP1/FemP2) exp(-x1/FemP2)
    assert cold["a21"] == "Femp1*x3**2*exp(-x1/Femp2)/(Femp2**2*m)"

    def refuse(jac):
        raise AssertionError("the closed forms were recomputed")

    monkeypatch.setattr(plant_module, "symbolic_entries", refuse)
    warm = _builder(("x10=8.1 mm",))  # a new parameter value: the same structure
    assert warm.symbolic == cold


@pytest.mark.parametrize(
    "content",
    [
        "not json",
        json.dumps({"entries": {"a21": 3}}),
        json.dumps({"entries": {"__import__('os')": "x"}}),
        json.dumps({"entries": {"a21": "x"}, "code": "print(1)"}),
        json.dumps(["a21", "x"]),
    ],
)
def test_a_corrupt_entry_is_a_miss(monkeypatch, tmp_path, content):
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path))
    expected = _builder().symbolic
    (entry,) = _entries_dir(tmp_path).glob("*.json")
    entry.write_text(content, encoding="utf-8")
    assert _builder().symbolic == expected
    assert json.loads(entry.read_text(encoding="utf-8")) == {"entries": expected}


def test_the_cache_dir_rule_is_the_design_caches(monkeypatch, tmp_path):
    from maglev_design.cli import cache

    monkeypatch.delenv("MAGLEV_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir() == cache.cache_dir() == tmp_path / "maglev-design"


def _design(cache: Path, x10: str) -> bytes:
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(cache)}
    cmd = [sys.executable, "-m", "maglev_design", "design", str(MLS), "--json", "--no-cache"]
    run = subprocess.run(
        [*cmd, "--set", f"x10={x10}"], cwd=ROOT, env=env, capture_output=True, check=True
    )
    return run.stdout


def test_an_edit_with_a_warm_structure_cache_gives_the_cold_document(tmp_path):
    cold = _design(tmp_path / "cold", "7.9 mm")
    warm_dir = tmp_path / "warm"
    _design(warm_dir, "8.3 mm")  # fills the structure cache with another value
    assert _design(warm_dir, "7.9 mm") == cold
