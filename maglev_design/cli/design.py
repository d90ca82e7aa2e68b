"""``maglev design SPEC``: the main job.  Parse, call the pipeline, render; nothing else."""

from __future__ import annotations

import json as jsonlib
from pathlib import Path

from maglev_design.cli import cache
from maglev_design.cli.console import IMPOSSIBLE, OK, err, out, run_command


def compute_document(spec_path: Path, overrides: tuple[str, ...], only: tuple[str, ...]) -> dict:
    """Load, validate and design (the slow path; imports the numeric stack)."""
    from maglev_design.emit.document import build_document
    from maglev_design.errors import UsageError
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec

    spec = load_spec(spec_path, overrides)
    unknown = [n for n in only if n not in {d.name for d in spec.designs}]
    if unknown:
        names = ", ".join(d.name for d in spec.designs) or "none"
        raise UsageError(f"--design {unknown[0]}: no such design in {spec_path} (designs: {names})")
    return build_document(run(spec, only), overrides)


def main(spec_path: Path, overrides: tuple[str, ...], *, json: bool, symbolic: bool,
         only: tuple[str, ...], use_cache: bool) -> int:
    def body() -> int:
        from maglev_design.spec.load import read_spec_file

        _, data = read_spec_file(spec_path)
        key = cache.cache_key(str(spec_path), data, overrides, only)
        doc = cache.load(key) if use_cache else None
        if doc is None:
            doc = compute_document(spec_path, overrides, only)
            cache.store(key, doc)
        if json:
            out(jsonlib.dumps(doc, indent=2))
        else:
            from maglev_design.emit.human import render

            render(doc, symbolic=symbolic)
        failed = doc.get("error", {}).get("designs", {})
        for name, reason in failed.items():
            err(f"design '{name}' cannot be met: {reason}")
        return IMPOSSIBLE if failed else OK

    return run_command(body)
