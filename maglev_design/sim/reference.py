"""Reference profiles for simulations: ``"8mm + 2mm*square(0.5Hz)"``, ``"x10 + 0.1mm*step(0.05s)"``.

A profile is a restricted math expression (:mod:`maglev_design.spec.expr`, never ``eval``) of the
time ``t`` (s), the spec's parameters and derived constants, and ``y0`` (the output at the
operating point), with three extra functions allowed for profiles only:

* ``step(t0)``: 0 before ``t0``, 1 from ``t0`` on;
* ``square(f)``: +1 on the first half of each period ``1/f`` (from ``t = 0``), -1 on the second;
* ``sine(f)``: ``sin(2*pi*f*t)``.

A number may carry a unit written right after it (``8mm``, ``2 mm``, ``0.5Hz``, ``50ms``); it is
converted to SI with :mod:`maglev_design.spec.units` before parsing.  The profile's value is in the
SI unit of the model output (m for a position); frequencies are in Hz (cycles per second).

Only the standard library and numpy are imported.
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from maglev_design.errors import ExpressionError, UnitError
from maglev_design.sim.arrays import NUMPY_FUNCTIONS
from maglev_design.spec.expr import Expression, parse_expression
from maglev_design.spec.units import dimension_name, parse_unit

#: the functions a reference profile may call on top of the spec's (name -> (min, max) arguments)
REFERENCE_FUNCTIONS: dict[str, tuple[int, int | None]] = {
    "step": (1, 1),
    "square": (1, 1),
    "sine": (1, 1),
}

# a number (not part of a name such as x10) followed by a unit word that is not a function call
_QUANTITY = re.compile(
    r"(?<![A-Za-z0-9_.])((?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)(?![eE][+-]?\d)[ ]?([A-Za-zµ%°]+)(?![A-Za-z0-9_(])"
)


@dataclass(frozen=True)
class Reference:
    """A parsed reference profile: call it with an array of times to get the reference values.

    Examples
    --------
    >>> r = parse_reference("8mm + 2mm*square(0.5Hz)")
    >>> [round(float(v), 6) for v in r([0.0, 0.5, 1.5])]
    [0.01, 0.01, 0.006]
    >>> [float(v) for v in parse_reference("1mm*step(0.1s)")([0.0, 0.1])]
    [0.0, 0.001]
    """

    text: str
    expression: Expression
    values: Mapping[str, float]

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(
            np.asarray(_evaluate(self.expression.tree, t, self.values), dtype=float), t.shape
        ).copy()

    def breakpoints(self, t_end: float) -> list[float]:
        """Times in ``(0, t_end)`` where the profile jumps (step times, square half periods)."""
        out: set[float] = set()
        _collect_breaks(self.expression.tree, self.values, t_end, out)
        return sorted(b for b in out if 0.0 < b < t_end)


def convert_units(text: str, output_unit: str | None = None) -> str:
    """Replace every ``<number><unit>`` of ``text`` by its SI value.

    Examples
    --------
    >>> convert_units("8mm + 2 mm*square(0.5Hz)")
    '0.008 + 0.002*square(0.5)'
    >>> convert_units("x10 + 1e-4*step(20ms)")
    'x10 + 1e-4*step(0.02)'
    """

    def repl(match: re.Match) -> str:
        number, unit = match.group(1), match.group(2)
        try:
            u = parse_unit(unit)
        except UnitError as exc:
            raise ExpressionError(
                f"'{number}{unit}': {exc} (write a product as {number}*{unit})"
            ) from None
        if allowed is not None and u.dims not in allowed:
            raise ExpressionError(
                f"reference profile: '{number} {unit}' is a {dimension_name(u.dims)}; the output "
                f"is in {output_unit} (times in s, frequencies in Hz, plain numbers)"
            )
        return repr(float(number) * u.scale)

    allowed = None
    if output_unit is not None:  # a quantity of any other dimension is a typing slip (issue 19)
        allowed = {parse_unit(x).dims for x in ("1", "s", "Hz", output_unit)}
    return _QUANTITY.sub(repl, text)


def parse_reference(
    text: str, values: Mapping[str, float] | None = None, output_unit: str | None = None
) -> Reference:
    """Parse a reference profile; ``values`` gives the names it may use besides ``t``.

    With ``output_unit`` (the SI unit of the model output) a number may only carry that unit's
    dimension, a time, a frequency or none: ``5 kg`` is refused as a position.

    Raises :class:`~maglev_design.errors.ExpressionError` for anything the restricted parser
    refuses, an unknown unit, or an undefined name.

    Examples
    --------
    >>> float(parse_reference("y0 + 0.5mm", {"y0": 0.008})(0.0))
    0.0085
    """
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError("empty reference profile")
    expr = parse_expression(convert_units(text, output_unit), functions=REFERENCE_FUNCTIONS)
    known = dict(values or {})
    unknown = sorted(expr.symbols - set(known) - {"t"})
    if unknown:
        names = ", ".join(sorted(known)) or "none"
        raise ExpressionError(
            f"reference profile: undefined name '{unknown[0]}' (use t, numbers with units, "
            f"or one of: {names})"
        )
    return Reference(text.strip(), expr, known)


# -- vectorised evaluation of the checked tree ----------------------------------------------------
_SIGNALS = {
    "step": lambda t, at: np.where(t >= at, 1.0, 0.0),
    "square": lambda t, f: np.where(np.mod(t * f, 1.0) < 0.5, 1.0, -1.0),
    "sine": lambda t, f: np.sin(2 * math.pi * f * t),
    "min": lambda t, *args: np.minimum.reduce(np.broadcast_arrays(*args)),
    "max": lambda t, *args: np.maximum.reduce(np.broadcast_arrays(*args)),
}
_OPS = {"add": operator.add, "sub": operator.sub, "mul": operator.mul, "div": operator.truediv}


def _evaluate(tree: tuple, t: np.ndarray, values: Mapping[str, float]):
    kind = tree[0]
    if kind == "num":
        return float(tree[1])
    if kind == "pi":
        return math.pi
    if kind == "name":
        return t if tree[1] == "t" else float(values[tree[1]])
    if kind == "neg":
        return -_evaluate(tree[1], t, values)
    if kind == "call":
        return _call(tree[1], [_evaluate(a, t, values) for a in tree[2]], t)
    result = _evaluate(tree[1], t, values)
    with np.errstate(all="ignore"):
        for op, sub in tree[2]:
            result = _OPS.get(op, np.power)(result, _evaluate(sub, t, values))
    return result


def _call(name: str, args: list, t: np.ndarray):
    with np.errstate(all="ignore"):
        if name in _SIGNALS:
            return _SIGNALS[name](t, *args)
        return NUMPY_FUNCTIONS[name](*args)


def _collect_breaks(
    tree: tuple, values: Mapping[str, float], t_end: float, out: set[float]
) -> None:
    kind = tree[0]
    if kind == "call":
        name = tree[1]
        if name in ("step", "square"):
            value = np.asarray(_evaluate(tree[2][0], np.zeros(1), values), dtype=float).ravel()
            arg = float(value[0]) if value.size else math.nan
            if name == "step" and math.isfinite(arg):
                out.add(arg)
            elif name == "square" and math.isfinite(arg) and arg > 0:
                half = 0.5 / arg
                n = int(min(t_end / half, 10_000))
                out.update(k * half for k in range(1, n + 1))
        for a in tree[2]:
            _collect_breaks(a, values, t_end, out)
    elif kind == "neg":
        _collect_breaks(tree[1], values, t_end, out)
    elif kind == "ops":
        _collect_breaks(tree[1], values, t_end, out)
        for _, sub in tree[2]:
            _collect_breaks(sub, values, t_end, out)
