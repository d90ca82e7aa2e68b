"""Work that depends only on a model's text, done once and kept on disk (issue 17).

The closed forms of the Jacobian entries (``a21 = x3**2*FemP1*exp(-x1/FemP2)/(m*FemP2**2)``) come
from ``sympy.simplify``: 24 calls and a lazy import of ``sympy.physics.units`` cost more than the
rest of the plant.  They depend on the model's equations only, not on any parameter value, so a
``--set`` edit or a new parameter value reuses them.

Entries live in ``<cache dir>/structure/<key>.json`` beside the design cache (the same directory
rule as :func:`maglev_design.cli.cache.cache_dir`, which this layer may not import), keyed by the
SHA-256 of the tool version, this module's and ``linearize.py``'s sources and the Jacobians'
``srepr``.  The entries of the model texts of the shipped specs are also shipped in the package
(``maglev_design/model/precomputed/<key>.json``, written by ``python -m
maglev_design.precompute``), read before the cache directory; ``MAGLEV_PRECOMPUTED=0`` ignores
them (the tests of the cold route).  SECURITY: an entry holds plain strings shown to a person; nothing read back is
evaluated, parsed as code or unpickled, and an entry that is not exactly ``{"entries": {name:
text}}`` with names like ``a21``/``b3`` is a miss.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Callable
from pathlib import Path

from maglev_design import __version__

_NAME = re.compile(r"[abcd]\d*")
_SOURCES = ("structure_cache.py", "linearize.py")
#: the entries shipped in the package (same names and format as the cache directory's)
PRECOMPUTED = Path(__file__).resolve().parent / "precomputed"


def precomputed_enabled() -> bool:
    """Whether the shipped entries are read (``MAGLEV_PRECOMPUTED=0`` switches them off)."""
    return os.environ.get("MAGLEV_PRECOMPUTED", "1") != "0"


def cache_dir() -> Path:
    """``$MAGLEV_CACHE_DIR``, else ``$XDG_CACHE_HOME/maglev-design``, else ``~/.cache/...``."""
    if os.environ.get("MAGLEV_CACHE_DIR"):
        return Path(os.environ["MAGLEV_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "maglev-design"


def structure_key(jac) -> str:
    """SHA-256 of what the closed forms depend on: tool, code and the symbolic Jacobians."""
    import sympy

    here = Path(__file__).resolve().parent
    h = hashlib.sha256(__version__.encode())
    for name in _SOURCES:
        h.update(hashlib.sha256((here / name).read_bytes()).digest())
    for M in jac:
        h.update(sympy.srepr(M).encode())
    return h.hexdigest()


def _valid(value: object) -> bool:
    if not isinstance(value, dict) or set(value) != {"entries"}:
        return False
    entries = value["entries"]
    return isinstance(entries, dict) and all(
        isinstance(k, str) and _NAME.fullmatch(k) and isinstance(v, str) and len(v) < 100_000
        for k, v in entries.items()
    )


def _read(path: Path) -> dict[str, str] | None:
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    return dict(value["entries"]) if _valid(value) else None


def cached_entries(jac, compute: Callable[[object], dict[str, str]]) -> dict[str, str]:
    """``compute(jac)`` (the closed forms), read from the structure cache when it holds them."""
    try:
        key = structure_key(jac)
    except OSError:
        return compute(jac)
    if precomputed_enabled():
        shipped = _read(PRECOMPUTED / f"{key}.json")
        if shipped is not None:
            return shipped
    path = cache_dir() / "structure" / f"{key}.json"
    found = _read(path)
    if found is not None:
        return found
    entries = compute(jac)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{key}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"entries": entries}), encoding="utf-8")
        os.replace(tmp, path)
    except OSError:
        pass
    return entries
