"""Formulas derived from a topology's node equations, kept on disk between runs.

A topology's transfer-function coefficients and DC node voltages depend on its circuit only, yet
deriving them (:mod:`~maglev_design.circuits.symbolic`) costs sympy most of a second for a spec's
stages, which a parameter edit should not pay again.  Each formula is kept as the text of the
arithmetic expression sympy's ``lambdify(..., "math")`` generates for it, and evaluated by
:class:`Formula`, a small interpreter of that arithmetic alone: numbers, the argument names,
``+ - * / **``, unary minus and a few ``math`` functions.  So nothing read from the cache is ever
executed as code, a freshly derived formula and a cached one evaluate the same way (operation by
operation, as Python evaluates the generated function: the same bits), and an entry that does not
parse, names anything else or does not match its key is a miss (derived again and rewritten).

Entries live in ``formulas/`` of the design cache directory (``$MAGLEV_CACHE_DIR``, else
``$XDG_CACHE_HOME/maglev-design``, else ``~/.cache/maglev-design``, as ``maglev design`` uses),
one JSON file per formula, named by the SHA-256 of the circuit and formula asked for, the tool
version, the sympy version and the source of the derivation (this module, ``symbolic.py``,
``stages/base.py`` and ``stages/differentiator.py``).  An unwritable directory only means no
cache.  :func:`cached_numbers` keeps plain numbers the same way (the differentiator's feedback
factor for given part values, which sympy computes with the values substituted).

Shipped in the package, read before the cache directory: ``precomputed/formulas.json`` holds every
registered topology's formulas (each variant, the transfer function and every node's DC voltage)
and the numbers the shipped specs' designs ask for, so a first design needs no sympy.  Its entries
are keyed like the cache's but without the sympy version (:func:`shipped_key`: the shipped texts
are the tool's, whichever sympy is installed), parsed by the same :class:`Formula` and checked the
same way; ``python -m maglev_design.precompute`` writes it and a test regenerates it and compares
the bytes.  ``MAGLEV_PRECOMPUTED=0`` ignores it.
"""

from __future__ import annotations

import ast
import hashlib
import json
import math
import operator
import os
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path

from maglev_design import __version__
from maglev_design.errors import ExpressionError
from maglev_design.model.structure_cache import precomputed_enabled

FORMAT = 1
_HERE = Path(__file__).resolve().parent
_SOURCES = (
    _HERE / "formulas.py",
    _HERE / "symbolic.py",
    _HERE / "stages" / "base.py",
    _HERE / "stages" / "differentiator.py",
)
_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_FUNCTIONS = {n: getattr(math, n) for n in ("sqrt", "exp", "log", "sin", "cos", "tan", "atan")}
_CONSTANTS = {"pi": math.pi, "E": math.e}
#: the formulas and numbers shipped in the package (see the module's docstring)
PRECOMPUTED = _HERE / "precomputed" / "formulas.json"
#: set by the generator (:mod:`maglev_design.precompute`) to a dict: every formula and list of
#: numbers asked for is recorded there, by :func:`shipped_key`, as the shipped index holds it
RECORD: dict | None = None


class Formula:
    """Plain arithmetic of named arguments: ``Formula(("R1", "C1"), ("R1*C1",))(2.0, 3.0) -> 6.0``.

    ``texts`` holds one expression or, with ``listed``, the items of a list (what the function
    returns).  Raises :class:`~maglev_design.errors.ExpressionError` for anything but arithmetic of ``args`` (internal: the cache
    reads it as a miss, a derivation as "use the generated function itself").

    Examples
    --------
    >>> f = Formula(("C1", "R1"), ("(1/2)*C1*R1 + R1**2", "sqrt(R1) + 1"), listed=True)
    >>> f(2.0, 4.0)
    [20.0, 3.0]
    >>> Formula(("x",), ("__import__('os')",))
    Traceback (most recent call last):
    ...
    maglev_design.errors.ExpressionError: not plain arithmetic: Call
    """

    def __init__(self, args: Sequence[str], texts: Sequence[str], listed: bool = False) -> None:
        self.args, self.texts, self.listed = tuple(args), tuple(texts), listed
        index = {a: i for i, a in enumerate(self.args)}
        try:
            trees = [ast.parse(t, mode="eval").body for t in self.texts]
        except (SyntaxError, ValueError, TypeError) as exc:
            raise ExpressionError(f"does not parse: {exc}") from None
        self._items = [_compile(t, index) for t in trees]

    def __call__(self, *values: float):
        out = [item(values) for item in self._items]
        return out if self.listed else out[0]

    def as_json(self) -> dict:
        return {"args": list(self.args), "texts": list(self.texts), "listed": self.listed}


def _compile(node: ast.AST, index: dict[str, int]) -> Callable[[tuple], float]:
    """A closure that evaluates the arithmetic tree ``node`` on the argument tuple."""
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        value = node.value
        return lambda v: value
    if isinstance(node, ast.Name) and node.id in index:
        i = index[node.id]
        return lambda v: v[i]
    if isinstance(node, ast.Name) and node.id in _CONSTANTS:
        value = _CONSTANTS[node.id]
        return lambda v: value
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        op, a, b = _BINARY[type(node.op)], _compile(node.left, index), _compile(node.right, index)
        return lambda v: op(a(v), b(v))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        op, a = _UNARY[type(node.op)], _compile(node.operand, index)
        return lambda v: op(a(v))
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _FUNCTIONS
        and len(node.args) == 1
        and not node.keywords
    ):
        fn, a = _FUNCTIONS[node.func.id], _compile(node.args[0], index)
        return lambda v: fn(a(v))
    raise ExpressionError(f"not plain arithmetic: {type(node).__name__}")


def from_lambdify(args: Sequence[str], fn) -> Formula:
    """The :class:`Formula` of a function sympy's ``lambdify(args, expr, "math")`` generated.

    Its source (``def f(args): return <expr>`` or ``return [<expr>, ...]``) is read back, so the
    texts are exactly what that function evaluates."""
    import inspect

    source = inspect.getsource(fn)
    body = ast.parse(source).body[0]
    if not isinstance(body, ast.FunctionDef) or not isinstance(body.body[-1], ast.Return):
        raise ExpressionError("not a generated function of one return")
    if len(body.body) != 1:
        raise ExpressionError("the generated function has more than a return")
    value = body.body[-1].value
    listed = isinstance(value, ast.List)
    items = value.elts if listed else [value]
    return Formula(args, [ast.get_source_segment(source, e) for e in items], listed)


def cached(what: object, derive: Callable[[], Callable]) -> Callable:
    """The formula named by ``what`` (any JSON-able description of the circuit and the formula):
    from the shipped index or else the disk cache when a valid entry is there, else ``derive()``,
    kept when it is a :class:`Formula` (a generated function that is not plain arithmetic is used
    as it is)."""
    shipped = _shipped(what)
    found = _formula(shipped) if shipped is not None else None
    if found is None:
        key = _key(what)
        path = _directory() / f"{key}.json"
        found = _read(path, key)
        if found is None:
            found = derive()
            if isinstance(found, Formula):
                _write(path, {"format": FORMAT, "key": key, **found.as_json()})
    if RECORD is not None and isinstance(found, Formula):
        RECORD[shipped_key(what)] = {"what": what, **found.as_json()}
    return found


def cached_numbers(what: object, compute: Callable[[], Sequence[Sequence[float]]]) -> list:
    """Lists of floats named by ``what`` (which holds the inputs they were computed from): from
    the shipped index or else the disk cache when a valid entry is there, else ``compute()`` (and
    kept).  JSON keeps a float's every bit (``repr``), so a cached result is the computed one."""
    shipped = _shipped(what)
    numbers = _numbers(shipped) if shipped is not None else None
    if numbers is None:
        key = _key(what)
        path = _directory() / f"{key}.json"
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            ok = isinstance(data, dict) and data.get("format") == FORMAT and data.get("key") == key
            numbers = _numbers(data) if ok else None
        except (OSError, ValueError, RecursionError):
            pass  # missing, unreadable or corrupt: a miss
        if numbers is None:
            numbers = [[float(x) for x in row] for row in compute()]
            _write(path, {"format": FORMAT, "key": key, "numbers": numbers})
    if RECORD is not None:
        RECORD[shipped_key(what)] = {"what": what, "numbers": numbers}
    return numbers


def _numbers(data: dict) -> list | None:
    numbers = data.get("numbers")
    if isinstance(numbers, list) and all(
        isinstance(row, list) and all(type(x) is float for x in row) for row in numbers
    ):
        return numbers
    return None


def from_lambdify_or_itself(args: Sequence[str], fn) -> Callable:
    """:func:`from_lambdify`, or ``fn`` itself when its body is not plain arithmetic."""
    try:
        return from_lambdify(args, fn)
    except (ValueError, OSError, TypeError):  # not arithmetic, or no source to read
        return fn


def _read(path: Path, key: str) -> Formula | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError, MemoryError):
        return None  # missing or unreadable: a miss
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("key") != key:
        return None
    return _formula(data)


def _formula(data: dict) -> Formula | None:
    """The :class:`Formula` of an entry (cache file or shipped), ``None`` when it is corrupt."""
    try:
        args, texts, listed = data["args"], data["texts"], data["listed"]
        if not (
            isinstance(args, list)
            and isinstance(texts, list)
            and isinstance(listed, bool)
            and all(isinstance(x, str) for x in [*args, *texts])
            and (listed or len(texts) == 1)
        ):
            return None
        return Formula(args, texts, listed)
    except (ValueError, KeyError, TypeError, RecursionError, MemoryError):
        return None  # corrupt: a miss


def shipped_key(what: object) -> str:
    """The key of ``what`` in the shipped index: the cache's key without the sympy version."""
    payload = json.dumps([FORMAT, __version__, _derivation(), what])
    return hashlib.sha256(payload.encode()).hexdigest()


def _shipped(what: object) -> dict | None:
    """The shipped entry of ``what`` (a dict, not yet checked), or ``None``."""
    if not precomputed_enabled():
        return None
    entry = _index().get(shipped_key(what))
    # the entry names what it answers: anything else under that key is a miss
    ok = isinstance(entry, dict) and entry.get("what") == json.loads(json.dumps(what))
    return entry if ok else None


@lru_cache(maxsize=1)
def _index() -> dict:
    """The shipped index's entries (``{}`` when it is missing or not an index)."""
    try:
        data = json.loads(PRECOMPUTED.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        return {}
    entries = data.get("entries")
    return entries if isinstance(entries, dict) else {}


def _write(path: Path, data: dict) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(data), encoding="utf-8")
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only or full disk: no cache


def _directory() -> Path:
    """``formulas/`` of the design cache directory (the rule of ``maglev_design/cli/cache.py``;
    the core does not import the CLI)."""
    if os.environ.get("MAGLEV_CACHE_DIR"):
        base = Path(os.environ["MAGLEV_CACHE_DIR"])
    else:
        home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = Path(home) / "maglev-design"
    return base / "formulas"


def _key(what: object) -> str:
    payload = json.dumps([FORMAT, __version__, _sympy_version(), _derivation(), what])
    return hashlib.sha256(payload.encode()).hexdigest()


@lru_cache(maxsize=1)
def _derivation() -> str:
    h = hashlib.sha256()
    for p in _SOURCES:
        h.update(p.read_bytes())
    return h.hexdigest()


@lru_cache(maxsize=1)
def _sympy_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("sympy")
    except metadata.PackageNotFoundError:
        return "none"
