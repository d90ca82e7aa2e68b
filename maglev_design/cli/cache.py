"""A content-addressed cache of design documents, so a repeated design is instant.

The key is the SHA-256 of everything the document depends on: the spec file's bytes and the path
given, the ``--set`` overrides, the selected designs, the tool version and a fingerprint of the
installed package's sources (so editing the code, or upgrading, never serves a stale result).
The cache lives in ``$MAGLEV_CACHE_DIR``, else ``$XDG_CACHE_HOME/maglev-design``, else
``~/.cache/maglev-design``; ``--no-cache`` bypasses it, and any unreadable entry is recomputed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from maglev_design import __version__

_PACKAGE = Path(__file__).resolve().parent.parent


def cache_dir() -> Path:
    if os.environ.get("MAGLEV_CACHE_DIR"):
        return Path(os.environ["MAGLEV_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "maglev-design"


def _source_fingerprint() -> str:
    h = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        # the contents, not the size and mtime: a same-size edit with a kept mtime (a checkout,
        # `cp -p`, a wheel's fixed timestamps) must not serve a stale document
        h.update(f"{path.relative_to(_PACKAGE)}:".encode())
        h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def cache_key(
    spec_path: str, spec_bytes: bytes, overrides: tuple[str, ...], only: tuple[str, ...]
) -> str:
    payload = json.dumps(
        [
            __version__,
            _source_fingerprint(),
            spec_path,
            hashlib.sha256(spec_bytes).hexdigest(),
            list(overrides),
            list(only),
        ]
    )
    return hashlib.sha256(payload.encode()).hexdigest()


def valid_document(doc: object, as_written: bool = False) -> bool:
    """Whether a cache entry is a design document of this tool version and schema.

    The top-level fields the shipped schema requires must be there with their JSON types, and the
    ``schema_version`` and ``tool.version`` must be this build's; with ``jsonschema`` installed the
    whole schema is checked, unless the entry is byte for byte the text this tool wrote
    (``as_written``: its digest matches the one stored beside it; ``jsonschema``'s import and
    check were 0.12 s of a 0.3 s repeated design)."""
    from importlib import resources

    schema = json.loads(
        resources.files("maglev_design")
        .joinpath("schemas", "design-output.schema.json")
        .read_text(encoding="utf-8")
    )
    version = schema["properties"]["schema_version"]["const"]  # emit/document.py SCHEMA_VERSION
    if not isinstance(doc, dict) or doc.get("schema_version") != version:
        return False
    tool = doc.get("tool")
    if not isinstance(tool, dict) or tool.get("version") != __version__:
        return False
    kinds = {"object": dict, "array": list, "string": str, "integer": int}
    for name in schema.get("required", []):
        want = kinds.get(schema["properties"].get(name, {}).get("type"), object)
        if name not in doc or not isinstance(doc[name], want):
            return False
    if as_written:
        return True
    try:
        import jsonschema
    except ImportError:
        return True
    return jsonschema.Draft202012Validator(schema).is_valid(doc)


def load(key: str) -> dict | None:
    """The cached document, or None when absent, unreadable or not a valid document."""
    try:
        text = (cache_dir() / f"{key}.json").read_text(encoding="utf-8")
        doc = json.loads(text)
    except (OSError, ValueError):
        return None
    return doc if valid_document(doc, as_written=_as_written(key, text)) else None


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _as_written(key: str, text: str) -> bool:
    """Whether ``text`` is the entry :func:`store` wrote (the digest beside it matches)."""
    try:
        return (cache_dir() / f"{key}.sha256").read_text(encoding="ascii") == _digest(text)
    except (OSError, ValueError):
        return False


def store(key: str, document: dict) -> None:
    """Write atomically; a cache that cannot be written is silently skipped."""
    directory = cache_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        text = json.dumps(document)
        tmp = directory / f".{key}.{os.getpid()}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, directory / f"{key}.json")
        tmp.write_text(_digest(text), encoding="ascii")
        os.replace(tmp, directory / f"{key}.sha256")
    except OSError:
        pass


def load_value(key: str, tag: str):
    """A computed value (plot data, a simulation) stored next to the document of ``key``, or None.

    Pickled: the cache directory is the user's own and every entry is keyed by the SHA-256 of the
    spec, the overrides and the package's sources, so an entry is only read back by the code
    that wrote it; anything unreadable is recomputed.
    """
    import pickle

    try:
        with open(cache_dir() / f"{key}-{tag}.pickle", "rb") as fh:
            return pickle.load(fh)
    except Exception:
        return None


def store_value(key: str, tag: str, value) -> None:
    """Write ``value`` atomically for :func:`load_value`; skipped when it cannot be pickled."""
    import pickle

    directory = cache_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        tmp = directory / f".{key}-{tag}.{os.getpid()}.tmp"
        tmp.write_bytes(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, directory / f"{key}-{tag}.pickle")
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        pass
