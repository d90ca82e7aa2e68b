"""Dispatch a design of the spec to its synthesis method (filled as methods land)."""

from __future__ import annotations

from maglev_design.errors import DesignError


def run_design(ds, nominal, cases):
    raise DesignError(f"design kind '{ds.kind}' is not available yet", design=ds.name)
