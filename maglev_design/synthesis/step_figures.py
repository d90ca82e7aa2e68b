"""Closed loops of the frequency-domain designs and their step figures from the modal expansion.

Fast enough to search a gain by its step response (UNMdP ch. 5.2: ``Kint`` by settling time).
"""

from __future__ import annotations

import math
from collections import OrderedDict

from maglev_design.analysis import is_stable, step_figures
from maglev_design.laws.common import ClosedLoop, StepFigures
from maglev_design.lti import TransferFunction


def closed_loop(T: TransferFunction, band: float, with_step: bool = True) -> ClosedLoop:
    """Poles, stability and (when stable and asked) step figures of the closed loop ``T``."""
    poles = T.poles()
    stable = is_stable(poles, T.dt)
    step = step_response_figures(T, band) if (stable and with_step) else None
    return ClosedLoop(poles, stable, step, T)


# A gain search asks for the same loop more than once (the sign choice and the bisection probe
# the same gains, the table shows the chosen one again): the figures of the last loops are kept,
# keyed by the exact bits of the coefficients (StepFigures is frozen, so sharing it is safe).
_MEMO: OrderedDict[tuple, StepFigures | None] = OrderedDict()
_MEMO_SIZE = 512


def step_response_figures(
    T: TransferFunction, band: float = 0.02, points: int = 40001
) -> StepFigures | None:
    """Step figures of ``T`` (see :func:`modal_step_figures`), remembered for the latest loops.

    Examples
    --------
    >>> T = TransferFunction((100.0,), (1.0, 2.0, 100.0))
    >>> step_response_figures(T) is step_response_figures(T)        # computed once
    True
    """
    import numpy as np

    key = (
        np.asarray(T.num, float).tobytes(),
        np.asarray(T.den, float).tobytes(),
        T.dt,
        float(band),
        int(points),
    )
    if key in _MEMO:
        _MEMO.move_to_end(key)
        return _MEMO[key]
    out = modal_step_figures(T, band, points)
    _MEMO[key] = out
    if len(_MEMO) > _MEMO_SIZE:
        _MEMO.popitem(last=False)
    return out


def modal_step_figures(
    T: TransferFunction, band: float = 0.02, points: int = 40001
) -> StepFigures | None:
    """Step figures of a stable ``T`` from its modal (residue) expansion; ``None`` when unstable.

    ``y(t) = T(0) + sum_i N(p_i)/(p_i D'(p_i)) e^(p_i t)`` (continuous) or
    ``y[n] = T(1) + sum_i N(p_i) p_i^n/((p_i - 1) D'(p_i))`` (discrete), on a grid of ``points``
    samples long enough for the slowest pole to settle: much faster than a simulation, which
    matters when a gain is searched by its step response.  Repeated poles fall back to
    :func:`maglev_design.analysis.step_figures`.

    The figures are those of the whole grid (the last sample outside the band, the largest
    sample), but only the samples that can decide them are computed (:func:`_decisive_samples`):
    a bound on the response between two computed samples rules the others out.

    Examples
    --------
    >>> f = modal_step_figures(TransferFunction((100.0,), (1.0, 2.0, 100.0)))
    >>> round(f.overshoot, 3), round(f.steady_state, 6)
    (0.729, 1.0)
    """
    import numpy as np

    T = T.monic()
    poles = np.roots(T.den)
    if not is_stable(poles, T.dt) or len(T.num) > len(T.den):
        return None
    dD = np.polyder(np.asarray(T.den))
    spread = (
        np.min(np.abs(poles[:, None] - poles[None, :]) + np.eye(len(poles)) * 1e300)
        if len(poles) > 1
        else 1.0
    )
    if spread <= 1e-6 * max(1.0, float(np.max(np.abs(poles)))):
        return step_figures(T, band)
    grid = _ModalGrid(T, poles, dD, band, points)
    if grid.final == 0:
        return None
    final = grid.final
    found = _decisive_samples(grid, band)
    last = found.last_out  # the last sample outside the band
    settling = float(grid.t[min(last + 1, grid.n - 1)]) if last >= 0 else 0.0
    peak = found.peak
    overshoot = max(0.0, (peak - abs(final)) / abs(final))
    return StepFigures(overshoot=overshoot, settling_time=settling, steady_state=final, peak=peak)


class _ModalGrid:
    """The sampled modal solution: grid, final value, and the samples at chosen rows.

    ``values(rows)`` is ``final + Re(E[rows] @ res)`` with ``E`` the grid's matrix of modes; the
    rows are gathered in aligned runs (:func:`_rows`) so that every value is the one the whole
    grid's product gives, bit for bit.  For the bounds, ``rates`` write the modes as
    ``res_i e^(rate_i tau)`` in the grid's variable ``tau`` (time, or the sample number; ``-inf``
    for a pole at z = 0, whose ``|res_i|`` sum is ``lost`` after the first sample).
    """

    def __init__(self, T: TransferFunction, poles, dD, band: float, points: int):
        import numpy as np

        num = np.asarray(T.num)
        self.at_rest = False
        if T.dt is None:
            self.final = float(np.polyval(num, 0.0) / np.polyval(T.den, 0.0))
            slowest = max(float(np.min(-poles.real)), 1e-9)
            t_end = 1.5 * -math.log(band / 10) / slowest
            self.t = self.tau = np.linspace(0.0, t_end, points)
            res = np.polyval(num, poles) / (poles * np.polyval(dD, poles))
            # a direct feed-through jumps at t = 0+, the response starts from rest
            self.at_rest = len(num) == len(T.den)
            self.rates, self.lost = poles, 0.0
        else:
            self.final = float(np.polyval(num, 1.0) / np.polyval(T.den, 1.0))
            slowest = max(float(np.min(-np.log(np.abs(poles) + 1e-300))) / T.dt, 1e-9)
            n = max(int(math.ceil(1.5 * -math.log(band / 10) / slowest / T.dt)), 10)
            k = np.arange(n + 1) if n < points else _distinct(np.round(np.linspace(0, n, points)))
            res = np.polyval(num, poles) / ((poles - 1) * np.polyval(dD, poles))
            self.k, self.t, self.tau = k, k * T.dt, k.astype(float)
            zero = np.abs(poles) == 0  # a pole at z = 0 acts at n = 0 only
            logs = np.log(np.where(zero, 1.0, poles).astype(complex))  # z^n = e^(n log z)
            self.rates = np.where(zero, -np.inf, logs)
            self.lost = float(np.sum(np.abs(res[zero])))
        self.poles, self.res, self.dt, self.n = poles, res, T.dt, len(self.t)

    def values(self, rows):
        """The samples at ``rows`` (aligned runs, see :func:`_rows`), as the whole grid has them."""
        import numpy as np

        if self.dt is None:
            return self.final + np.real(np.exp(np.outer(self.t[rows], self.poles)) @ self.res)
        return self.final + np.real(np.power.outer(self.poles, self.k[rows]).T @ self.res)


def _distinct(ascending):
    """``np.unique`` of an ascending array (which imports ``numpy.ma``, 30-70 ms, to ask whether
    the array is masked).

    Examples
    --------
    >>> import numpy as np
    >>> _distinct(np.array([0.0, 0.0, 1.0, 2.0, 2.0])).tolist()
    [0.0, 1.0, 2.0]
    """
    import numpy as np

    return ascending[np.concatenate(([True], ascending[1:] != ascending[:-1]))]


# The grid is searched in levels: intervals of _FANOUT**m * _LEAF samples, each split into _FANOUT
# when it may hold the peak or the last sample outside the band, the smallest computed whole.
_LEAF = 16
_FANOUT = 16


def _decisive_samples(g: _ModalGrid, band: float) -> _Search:
    """The grid's largest sample and last sample outside the band, from the rows that decide them.

    Every other sample is provably neither above the largest computed sample nor outside the
    band after the last computed one outside it: between two computed samples ``y_l``, ``y_r``
    the response stays under ``(y_l + y_r + h D)/2`` and within ``final +- A`` (``D`` bounds
    ``|y'|`` and ``A`` bounds ``|y - final|`` from the left end on, every mode decaying; a margin
    covers the rounding of the samples).  An interval that may decide a figure is split until it is
    ``_LEAF`` samples long, which are then computed.  On the E-I designs' loops this computes about
    2 % of the samples; ``tests/test_step_figures_grid.py`` checks the figures against the whole
    grid's.
    """
    import numpy as np

    N = g.n
    s = _Search(g, band)
    if N < 4 * _FANOUT * _LEAF or not s.bounded:
        s.store(np.arange(N))
        return s
    stride = _LEAF
    while stride * _FANOUT * 4 <= N:
        stride *= _FANOUT
    starts = np.arange(0, N, stride)
    s.store(_rows(starts[starts + 4 <= s.end], 4, N, s.end))
    while True:
        starts = starts[s.undecided(starts, stride)]
        if not starts.size:
            break
        if stride == _LEAF:
            s.store(_rows(starts[starts < s.end], _LEAF, N))
            break
        stride //= _FANOUT
        starts = (starts[:, None] + np.arange(0, stride * _FANOUT, stride)).ravel()
        starts = starts[starts < N]
        new = starts[(starts + 4 <= s.end) & (starts % (stride * _FANOUT) != 0)]
        if new.size:  # the parents' starts are known already
            s.store(_rows(new, 4, N))
    return s


def _rows(starts, length: int, N: int, end: int | None = None):
    """The rows ``[a, a + length)`` for each ``a`` in ``starts`` (cut at ``N``), then ``[end, N)``.

    The runs start on multiples of 4 and hold whole groups of 4 rows, except one that ends the
    grid: gathered so, each row sits where the whole grid's product has it (the BLAS kernel
    handles rows in groups of 4 and the last ``N % 4`` on their own), so its value is the same.
    """
    import numpy as np

    rows = (starts[:, None] + np.arange(length)).ravel()
    rows = rows[rows < N]
    if end is not None:
        rows = np.concatenate((rows, np.arange(end, N)))
    return rows


class _Search:
    """The computed samples, the largest one, the last one outside the band, and the bounds."""

    def __init__(self, g: _ModalGrid, band: float):
        import numpy as np

        self.g, self.final, self.sign = g, g.final, float(np.sign(g.final))
        self.thr = band * abs(g.final)
        self.y = np.empty(g.n)  # the samples at the rows stored, nothing meant elsewhere
        self.peak, self.last_out = -math.inf, -1
        # the final run: the last whole group of 4 rows and the ragged end (see _rows)
        self.end = max(g.n - g.n % 4 - 4, 0)
        live = g.rates != -math.inf
        mags = np.abs(g.res)
        self.bounded = bool(np.all(np.isfinite(g.res)) and np.all(np.isfinite(g.rates[live])))
        self.decay = g.rates.real[live]
        self.mag = mags[live]
        self.slope = mags[live] * np.abs(g.rates[live])
        total = float(np.sum(mags))
        # rounding of the samples: the sum of the modes, and e^(rate tau) (relative error
        # ~ eps |rate tau|, largest relative to the mode where |rate tau| ~ |rate/decay|)
        self.margin = 1e-9 * (abs(g.final) + total) + 1e-13 * float(
            np.sum(self.mag * (1 + np.abs(g.rates[live]) / np.abs(self.decay)))
        )

    def store(self, rows) -> None:
        import numpy as np

        v = self.g.values(rows)
        self.y[rows] = v
        if self.g.at_rest and rows[0] == 0:
            v = v.copy()
            v[0] = 0.0
        self.peak = max(self.peak, float(np.max(v * self.sign)))
        out = np.abs(v - self.final) > self.thr
        if out.any():
            self.last_out = max(self.last_out, int(rows[np.nonzero(out)[0][-1]]))

    def undecided(self, starts, stride: int):
        """Which intervals ``[a, a + stride]`` hold samples not computed that may decide a figure."""
        import numpy as np

        right = np.minimum(starts + stride, self.g.n - 1)
        tau = self.g.tau
        left = tau[starts]
        h = tau[right] - left
        modes = np.exp(np.outer(left, self.decay))
        envelope = modes @ self.mag * (1 + 1e-9)
        slope = modes @ self.slope * (1 + 1e-9)
        slack = self.margin + np.where(left == 0, self.g.lost, 0.0)
        yl, yr = self.y[starts], self.y[right]
        hi = np.minimum((yl + yr + h * slope) / 2, self.final + envelope) + slack
        lo = np.maximum((yl + yr - h * slope) / 2, self.final - envelope) - slack
        may_peak = (hi if self.sign > 0 else -lo) >= self.peak
        tol = 1e-9 * self.thr + 1e-12 * abs(self.final)
        may_leave = (hi - self.final > self.thr - tol) | (self.final - lo > self.thr - tol)
        hidden = starts + 4 < np.minimum(right, self.end)
        return hidden & (may_peak | (may_leave & (right - 1 > self.last_out)))
