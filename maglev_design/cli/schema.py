"""``maglev schema [spec|design]``: print one of the shipped JSON Schemas."""

from __future__ import annotations

from importlib import resources

from maglev_design.cli.console import INVALID, OK, err, out

FILES = {"spec": "spec.schema.json", "design": "design-output.schema.json"}


def main(kind: str) -> int:
    if kind not in FILES:
        err(f"error: unknown schema {kind!r}; expected one of: {', '.join(FILES)}")
        return INVALID
    out(
        resources.files("maglev_design")
        .joinpath("schemas", FILES[kind])
        .read_text(encoding="utf-8")
    )
    return OK
