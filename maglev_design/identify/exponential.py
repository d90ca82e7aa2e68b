"""The ESPE exponential laws by nonlinear least squares (``scipy.optimize.least_squares``).

* force law (Ec. 1.4) ``F = x3²·(P1/P2)·exp(-x1/P2)``: in the minimum-control experiment the
  position x1 is set and the current x3 that just lifts the ball (``F = m·g``) is measured, so
  the residual is taken in the measured current, ``x3(x1) = sqrt(F·P2/P1·exp(x1/P2))``;
* time-constant law (Ec. 1.5) ``fi(x1) = (P1/P2)·exp(-x1/P2)``, residual in fi.

Both start from the exact log-linear fit (``ln x3`` and ``ln fi`` are linear in x1), then refine
on the residual of the measured quantity.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from maglev_design.identify.quality import check_points, summarize
from maglev_design.identify.result import FitResult, IdentificationError

FORCE_UNITS = ("H", "m")
TIME_UNITS = ("m*s", "m")


def force_current(x1: np.ndarray, force: np.ndarray, p1: float, p2: float) -> np.ndarray:
    """The current that gives ``force`` at ``x1``: ``sqrt(F·P2/P1·exp(x1/P2))``."""
    return np.sqrt(force * p2 / p1 * np.exp(x1 / p2))


def time_constant(x1: np.ndarray, p1: float, p2: float) -> np.ndarray:
    """``fi(x1) = (P1/P2)·exp(-x1/P2)``."""
    return p1 / p2 * np.exp(-x1 / p2)


def _positive(values: np.ndarray, what: str) -> None:
    if np.any(values <= 0):
        raise IdentificationError(
            f"{what} must be positive at every point (the law is exponential)"
        )


def _start(x: np.ndarray, logy: np.ndarray) -> tuple[float, float]:
    """Slope and intercept of ``logy`` against ``x`` (exact log-linear fit)."""
    if np.ptp(x) == 0:
        raise IdentificationError("singular: every x is the same, the decay length cannot be found")
    slope, intercept = np.polyfit(x, logy, 1)
    return float(slope), float(intercept)


def _refine(residual, jac, p0: np.ndarray):
    from scipy.optimize import least_squares

    sol = least_squares(
        residual,
        p0,
        jac=jac,
        x_scale=np.abs(p0),
        method="lm",
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
        max_nfev=2000,
    )
    if not sol.success or not np.all(np.isfinite(sol.x)):
        raise IdentificationError(f"least squares did not converge: {sol.message}")
    return sol


def fit_force_law(
    x1: Sequence[float], x3: Sequence[float], force: Sequence[float] | float
) -> FitResult:
    """FemP1, FemP2 of ``F = x3²·(P1/P2)·exp(-x1/P2)`` from (x1, x3) at a known force.

    Examples
    --------
    >>> x1 = np.array([4e-3, 6e-3, 8e-3, 10e-3]); F = 0.0448 * 9.78
    >>> r = fit_force_law(x1, force_current(x1, F, 0.12, 0.0067), F)
    >>> round(r.values["P1"], 6), round(r.values["P2"], 7)
    (0.12, 0.0067)
    """
    x1 = np.asarray(x1, dtype=float)
    x3 = np.asarray(x3, dtype=float)
    f = np.broadcast_to(np.asarray(force, dtype=float), x1.shape).copy()
    check_points(len(x1), 2)
    _positive(x3, "the current x3")
    _positive(f, "the force")
    # ln x3 - ln(F)/2 = x1/(2 P2) + ln(P2/P1)/2
    slope, intercept = _start(x1, np.log(x3) - 0.5 * np.log(f))
    if slope == 0:
        raise IdentificationError(
            "the current does not change with x1: the decay length FemP2 is infinite"
        )
    p2 = 1.0 / (2.0 * slope)
    p1 = p2 * np.exp(-2.0 * intercept)
    warnings = []
    if p2 < 0:
        warnings.append("the current falls with x1: FemP2 < 0 (the data contradict the force law)")

    def residual(p):
        return force_current(x1, f, p[0], p[1]) - x3

    def jac(p):
        i = force_current(x1, f, p[0], p[1])
        return np.column_stack([-i / (2 * p[0]), i * (1 / (2 * p[1]) - x1 / (2 * p[1] ** 2))])

    sol = _refine(residual, jac, np.array([p1, p2]))
    pred = force_current(x1, f, *sol.x)
    return summarize(
        "least_squares",
        "scipy.optimize.least_squares on the current x3(x1) = "
        "sqrt(F*P2/P1*exp(x1/P2)), started from the log-linear fit",
        ["P1", "P2"],
        FORCE_UNITS,
        sol.x,
        jac(sol.x),
        x1,
        x3,
        pred,
        warnings,
    )


def fit_time_constant(x1: Sequence[float], fi: Sequence[float]) -> FitResult:
    """fiP1, fiP2 of ``fi(x1) = (P1/P2)·exp(-x1/P2)`` by nonlinear least squares on fi.

    Examples
    --------
    >>> x1 = np.linspace(4e-3, 13e-3, 7)
    >>> r = fit_time_constant(x1, time_constant(x1, 1.21e-3, 2.835e-2))
    >>> round(r.values["P1"], 8), round(r.values["P2"], 7)
    (0.00121, 0.02835)
    """
    x1 = np.asarray(x1, dtype=float)
    fi = np.asarray(fi, dtype=float)
    check_points(len(x1), 2)
    _positive(fi, "the time constant fi")
    slope, intercept = _start(x1, np.log(fi))
    warnings = []
    if slope >= 0:
        warnings.append("fi does not fall with x1 on the whole: fiP2 <= 0 (the law decays)")
    p2 = -1.0 / slope if slope != 0 else 1e3 * max(np.ptp(x1), 1e-12)
    p1 = p2 * np.exp(intercept) if slope != 0 else p2 * float(np.mean(fi))

    def residual(p):
        return time_constant(x1, p[0], p[1]) - fi

    def jac(p):
        v = time_constant(x1, p[0], p[1])
        return np.column_stack([v / p[0], v * (-1 / p[1] + x1 / p[1] ** 2)])

    sol = _refine(residual, jac, np.array([p1, p2]))
    pred = time_constant(x1, *sol.x)
    return summarize(
        "least_squares",
        "scipy.optimize.least_squares on fi(x1), started from the log-linear fit",
        ["P1", "P2"],
        TIME_UNITS,
        sol.x,
        jac(sol.x),
        x1,
        fi,
        pred,
        warnings,
    )
