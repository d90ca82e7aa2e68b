"""Writes the structure work shipped in the package (issue 17): ``python -m maglev_design.precompute``.

What depends on structure alone is derived with sympy once, here, and shipped as package data, so
that the first design of a shipped spec imports no sympy:

* ``maglev_design/model/precomputed/``: the numeric plan (:mod:`maglev_design.model.plan`) and the
  Jacobians' closed forms (:mod:`maglev_design.model.structure_cache`) of the model text of every
  spec in ``specs/``, the files the cold route writes into the cache directory, under the same
  names (their keys cover the tool version, the sources and the model text);
* ``maglev_design/circuits/precomputed/formulas.json``: every registered topology's formulas (each
  variant: the transfer function's coefficients and every node's DC voltage) and the numbers the
  shipped specs' designs ask for (:mod:`maglev_design.circuits.formulas`).

Each spec is designed (``maglev design --json``) with the shipped data switched off
(``MAGLEV_PRECOMPUTED=0``) and an empty cache directory, so everything comes from the sympy route
and its checks, exactly as a cold design of a user's spec; what it kept is copied.  The output is
deterministic: ``tests/test_precomputed.py`` runs this into a temporary directory and compares the
bytes with the shipped files, so a change of the key's sources or of the version fails the suite
until this is run again.  ``--out DIR`` writes ``DIR/model/precomputed`` and
``DIR/circuits/precomputed`` instead of the package's.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
SPECS = PACKAGE.parent / "specs"
#: the environment the derivation runs in: the shipped data off, the default solve budget
_ENV = {"MAGLEV_PRECOMPUTED": "0", "MAGLEV_SOLVE_SECONDS": None}


def _dump(value: object) -> str:
    return json.dumps(value, indent=1) + "\n"


def _variants(topo) -> list:
    """The topology and the variants its parts may select (e.g. a summer with or without its
    shunt), each once."""
    parts = set(topo.parts)
    refs = set(getattr(topo, "refs", {}).values())
    found = {}
    for t in [topo, *(topo.with_parts(parts - {r}) for r in sorted(parts))]:
        found.setdefault(json.dumps(t._circuit()), t)
    if refs:
        t = topo.with_parts(parts | refs)
        found.setdefault(json.dumps(t._circuit()), t)
    return list(found.values())


def _topology_formulas() -> None:
    """Ask for every topology variant's transfer function and DC node voltages."""
    from maglev_design.circuits.stages import TOPOLOGIES

    for name in sorted(TOPOLOGIES):
        for topo in _variants(TOPOLOGIES[name]):
            topo._compiled()
            for node in sorted({n for e in topo.elements for n in e.nodes} - {"0"}):
                topo._node_function(node)


def _design(spec: Path) -> None:
    from maglev_design.cli.design import compute_document

    compute_document(spec, (), ())


def generate(out: Path, specs: list[Path]) -> list[Path]:
    """Derive everything and write it under ``out``; the files written."""
    from maglev_design.circuits import formulas

    saved = {k: os.environ.get(k) for k in (*_ENV, "MAGLEV_CACHE_DIR")}
    with tempfile.TemporaryDirectory(prefix="maglev-precompute-") as cache:
        try:
            _set_environment({**_ENV, "MAGLEV_CACHE_DIR": cache})
            formulas.RECORD = {}
            for spec in specs:
                _design(spec)
            _topology_formulas()
            recorded = dict(sorted(formulas.RECORD.items()))
        finally:
            formulas.RECORD = None
            _set_environment(saved)
        return _write(out, Path(cache) / "structure", recorded)


def _set_environment(values: dict[str, str | None]) -> None:
    """Set each variable, or unset it where the value is ``None``."""
    for k, v in values.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _write(out: Path, structure: Path, recorded: dict) -> list[Path]:
    from maglev_design.circuits import formulas

    model, circuits = out / "model" / "precomputed", out / "circuits" / "precomputed"
    for place in (model, circuits):
        if place.is_dir():
            for old in place.glob("*.json"):
                old.unlink()
        place.mkdir(parents=True, exist_ok=True)
    written = []
    for entry in sorted(structure.glob("*.json")):
        path = model / entry.name
        path.write_text(_dump(json.loads(entry.read_text(encoding="utf-8"))), encoding="utf-8")
        written.append(path)
    path = circuits / "formulas.json"
    lines = ",\n".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in recorded.items())
    text = f'{{"format": {formulas.FORMAT}, "entries": {{\n{lines}\n}}}}\n'  # an entry a line
    path.write_text(text, encoding="utf-8")
    return [*written, path]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m maglev_design.precompute", description=__doc__)
    parser.add_argument("--out", type=Path, default=PACKAGE, help="package directory to write")
    args = parser.parse_args(argv)
    specs = sorted(SPECS.glob("*.yaml"))
    if not specs:
        parser.error(f"no specs in {SPECS} (run from a source checkout)")
    for path in generate(args.out, specs):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
