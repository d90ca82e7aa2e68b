"""The thesis' own methods, exactly as printed, so a user can reproduce the thesis.

* :func:`column_average` – ESPE tables 1.4 and 1.8: the plain mean of each column;
* :func:`pairwise_force_law` – ESPE Ec. 1.6–1.8: consecutive rows (1-2, 2-3, ...) give
  ``FemP2 = (x12 - x11)/(2·ln(x32/x31))`` and ``FemP1 = F·FemP2/(x31²·exp(-x11/FemP2))``; the
  pairs are averaged (table 1.6);
* :func:`pairwise_time_constant` – ESPE Ec. 1.9–1.11: ``fiP2 = (x12 - x11)/ln(fi1/fi2)``,
  ``fiP1 = fi1·fiP2/exp(-x11/fiP2)``, averaged (table 1.10);
* :func:`average_of` – the ESPE ki = mean of the static (1.4) and dynamic (1.8) values;
* :func:`~maglev_design.identify.linear.invert_line` – UNMdP eq. 4.4 solved from eq. 4.3.

Each result also carries R² and residuals of the averaged parameters on the same data, so the
thesis' figures can be compared with the least-squares fit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from maglev_design.identify.exponential import FORCE_UNITS, TIME_UNITS, force_current, time_constant
from maglev_design.identify.quality import check_points, r_squared
from maglev_design.identify.result import FitParameter, FitResult, IdentificationError, Pair


def column_average(values: Sequence[float], name: str, unit: str = "") -> FitResult:
    """The mean of a column, as the thesis averages its repeated experiments.

    >>> column_average([2.5564, 2.60069], "ki", "A").values["ki"]
    2.578545
    """
    y = np.asarray(values, dtype=float)
    check_points(len(y), 1)
    mean = float(np.mean(y))
    return _result(
        "average of the column (the thesis' mean)",
        [name],
        [unit],
        [mean],
        np.arange(1.0, len(y) + 1),
        y,
        np.full_like(y, mean),
        r2=False,
    )


def _result(
    how, names, units, values, x, y, predicted, pairs=(), warnings=(), notes=(), r2=True
) -> FitResult:
    n = len(y)
    rmse = float(np.sqrt(np.mean((predicted - y) ** 2))) if n else None
    params = tuple(
        FitParameter(nm, float(v), u) for nm, u, v in zip(names, units, values, strict=True)
    )
    return FitResult(
        "thesis",
        how,
        params,
        tuple(map(float, x)),
        tuple(map(float, y)),
        tuple(map(float, predicted)),
        r_squared(y, predicted) if r2 else None,
        rmse,
        n - len(names),
        tuple(pairs),
        tuple(warnings),
        tuple(notes),
    )


def _pairs(x: np.ndarray, y: np.ndarray):
    check_points(len(x), 2, " (a pairwise method needs two rows)")
    for i in range(len(x) - 1):
        if x[i + 1] == x[i] or y[i + 1] == y[i] or y[i] <= 0 or y[i + 1] <= 0:
            raise IdentificationError(
                f"rows {i + 1} and {i + 2} cannot be paired: equal x or y, or y <= 0 "
                "(the logarithm of the formula)"
            )
        yield i


def _negative(pairs: list[Pair], names: Sequence[str]) -> list[str]:
    out = []
    for name in names:
        bad = [f"{p.rows[0]}-{p.rows[1]}" for p in pairs if dict(p.values)[name] <= 0]
        if bad:
            out.append(
                f"the data cannot determine {name}: pairs {', '.join(bad)} give {name} <= 0 (the measured "
                "value rises where the law must fall); the average hides it"
            )
    return out


def pairwise_force_law(
    x1: Sequence[float], x3: Sequence[float], force: Sequence[float] | float
) -> FitResult:
    """ESPE Ec. 1.8 then Ec. 1.6 on each pair of consecutive rows, averaged (table 1.6).

    Examples
    --------
    >>> x1 = [0.00413, 0.00563, 0.00700]; x3 = [0.20978, 0.23978, 0.26250]
    >>> r = pairwise_force_law(x1, x3, 0.0448 * 9.78)
    >>> [round(dict(p.values)["P2"], 7) for p in r.pairs]
    [0.0056111, 0.0075666]
    """
    x1 = np.asarray(x1, dtype=float)
    x3 = np.asarray(x3, dtype=float)
    f = np.broadcast_to(np.asarray(force, dtype=float), x1.shape)
    pairs = []
    for i in _pairs(x1, x3):
        p2 = (x1[i + 1] - x1[i]) / (2 * np.log(x3[i + 1] / x3[i]))  # Ec. 1.8
        p1 = f[i] * p2 / (x3[i] ** 2 * np.exp(-x1[i] / p2))  # Ec. 1.6
        pairs.append(Pair((i + 1, i + 2), (("P1", float(p1)), ("P2", float(p2)))))
    p1 = float(np.mean([dict(p.values)["P1"] for p in pairs]))
    p2 = float(np.mean([dict(p.values)["P2"] for p in pairs]))
    with np.errstate(all="ignore"):
        pred = force_current(x1, f, p1, p2)
    return _result(
        "pairwise Ec. 1.8 (FemP2) and Ec. 1.6 (FemP1) on consecutive rows, then the mean (table 1.6)",
        ["P1", "P2"],
        FORCE_UNITS,
        [p1, p2],
        x1,
        x3,
        pred,
        pairs,
        _negative(pairs, ["P1", "P2"]),
    )


def pairwise_time_constant(x1: Sequence[float], fi: Sequence[float]) -> FitResult:
    """ESPE Ec. 1.11 then Ec. 1.9 on each pair of consecutive rows, averaged (table 1.10).

    Examples
    --------
    >>> r = pairwise_time_constant([0.00565, 0.00705], [0.03219, 0.03140])
    >>> round(r.values["P1"], 5), round(r.values["P2"], 5)
    (0.002, 0.05634)
    """
    x1 = np.asarray(x1, dtype=float)
    fi = np.asarray(fi, dtype=float)
    pairs = []
    for i in _pairs(x1, fi):
        p2 = (x1[i + 1] - x1[i]) / np.log(fi[i] / fi[i + 1])  # Ec. 1.11
        p1 = fi[i] * p2 / np.exp(-x1[i] / p2)  # Ec. 1.9
        pairs.append(Pair((i + 1, i + 2), (("P1", float(p1)), ("P2", float(p2)))))
    p1 = float(np.mean([dict(p.values)["P1"] for p in pairs]))
    p2 = float(np.mean([dict(p.values)["P2"] for p in pairs]))
    return _result(
        "pairwise Ec. 1.11 (fiP2) and Ec. 1.9 (fiP1) on consecutive rows, then the mean (table 1.10)",
        ["P1", "P2"],
        TIME_UNITS,
        [p1, p2],
        x1,
        fi,
        time_constant(x1, p1, p2),
        pairs,
        _negative(pairs, ["P1", "P2"]),
    )


def average_of(values: Sequence[float], sources: Sequence[str], unit: str = "") -> FitResult:
    """The mean of parameters of other fits (ESPE: ki = (2.54655 + 2.3463)/2 = 2.44643).

    >>> round(average_of([2.54655, 2.3463], ["static.ki", "dynamic.ki"], "A").values["value"], 6)
    2.446425
    """
    y = np.asarray(values, dtype=float)
    mean = float(np.mean(y))
    return _result(
        f"mean of {', '.join(sources)}",
        ["value"],
        [unit],
        [mean],
        np.arange(1.0, len(y) + 1),
        y,
        np.full_like(y, mean),
        r2=False,
    )
