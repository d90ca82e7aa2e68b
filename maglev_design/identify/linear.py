"""Linear least squares: lines, polynomials, the static actuator line, constants (means).

Every fit returns a frozen :class:`~maglev_design.identify.result.FitResult` with R², residuals
and standard errors; none prints.  Columns of the design matrix are scaled before solving, so a
polynomial in metres (x ~ 1e-2) stays well conditioned.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from maglev_design.identify.quality import check_points, summarize
from maglev_design.identify.result import FitResult, IdentificationError


def least_squares_columns(
    design: np.ndarray,
    y: np.ndarray,
    names: Sequence[str],
    units: Sequence[str],
    how: str,
    x: np.ndarray | None = None,
) -> FitResult:
    """Solve ``design @ beta ≈ y`` in the least-squares sense, with quality figures.

    Raises :class:`IdentificationError` when there are fewer points than parameters or the
    columns are linearly dependent (e.g. every x equal).

    Examples
    --------
    >>> A = np.column_stack([np.ones(3), np.array([1.0, 2.0, 3.0])])
    >>> r = least_squares_columns(A, np.array([3.0, 5.0, 7.0]), ["b", "a"], ["", ""], "line")
    >>> {k: round(v, 12) for k, v in r.values.items()}
    {'b': 1.0, 'a': 2.0}
    """
    design = np.asarray(design, dtype=float)
    y = np.asarray(y, dtype=float)
    n, p = design.shape
    check_points(n, p)
    norms = np.linalg.norm(design, axis=0)
    if np.any(norms == 0):
        raise IdentificationError("singular: a regressor is zero at every point")
    scaled, _, rank, _ = np.linalg.lstsq(design / norms, y, rcond=None)
    if rank < p:
        raise IdentificationError(
            f"singular: the x values cannot separate {p} parameters "
            f"(only {rank} independent; are all x equal?)"
        )
    beta = scaled / norms
    xs = design[:, 1] if x is None and p > 1 else (x if x is not None else np.zeros(n))
    return summarize("least_squares", how, names, units, beta, design, xs, y, design @ beta)


def fit_line(
    x: Sequence[float],
    y: Sequence[float],
    names: tuple[str, str] = ("a", "b"),
    units: tuple[str, str] = ("", ""),
    how: str = "",
) -> FitResult:
    """``y = a*x + b`` by least squares (``numpy.linalg.lstsq``).

    Examples
    --------
    >>> r = fit_line([2e-3, 3e-3, 4e-3, 5e-3], [22.64e-3, 18.8e-3, 16.44e-3, 14.9e-3])
    >>> round(r.values["a"], 3), round(r.values["b"], 4)
    (-2.558, 0.0271)
    """
    x = np.asarray(x, dtype=float)
    design = np.column_stack([x, np.ones_like(x)])
    return least_squares_columns(
        design,
        np.asarray(y, dtype=float),
        names,
        units,
        how or "linear least squares (numpy.linalg.lstsq)",
        x,
    )


def fit_polynomial(
    x: Sequence[float], y: Sequence[float], degree: int, units: Sequence[str] | None = None
) -> FitResult:
    """``y = c0 + c1*x + ... + cN*x^N`` by least squares.

    Examples
    --------
    >>> r = fit_polynomial([0.0, 1.0, 2.0, 3.0], [1.0, 2.0, 5.0, 10.0], 2)
    >>> [round(v, 9) for v in r.values.values()]
    [1.0, 0.0, 1.0]
    """
    x = np.asarray(x, dtype=float)
    design = np.column_stack([x**k for k in range(degree + 1)])
    names = [f"c{k}" for k in range(degree + 1)]
    return least_squares_columns(
        design,
        np.asarray(y, dtype=float),
        names,
        list(units or [""] * (degree + 1)),
        f"polynomial least squares, degree {degree}",
        x,
    )


def fit_constant(values: Sequence[float], name: str, unit: str = "") -> FitResult:
    """The least-squares constant of ``values``: their mean, with its standard error s/√n.

    Examples
    --------
    >>> r = fit_constant([1.0, 2.0, 3.0], "c")
    >>> round(r.values["c"], 12), round(r.parameter("c").stderr, 4)
    (2.0, 0.5774)
    """
    y = np.asarray(values, dtype=float)
    result = least_squares_columns(
        np.ones((len(y), 1)),
        y,
        [name],
        [unit],
        "least-squares constant (the mean) with standard error s/sqrt(n)",
        np.arange(1.0, len(y) + 1),
    )
    return replace(result, r2=None)  # R² compares with the mean: meaningless for the mean itself


def invert_line(a: float, b: float) -> tuple[float, float]:
    """The inverse of ``y = a*x + b``: ``x = y/a - b/a`` (UNMdP eq. 4.4 from eq. 4.3).

    >>> [float(f"{v:.4g}") for v in invert_line(194690.0, 675.96)]
    [5.136e-06, -0.003472]
    """
    if a == 0:
        raise IdentificationError("the line is flat (a = 0): it has no inverse")
    return 1.0 / a, -b / a
