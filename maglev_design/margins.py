"""Stability margins of a loop ``1 + L = 0``: the one function designs, sweeps, plots and the report use.

For a closed loop that is stable at the designed gain, scaling ``L`` by ``k`` moves a closed-loop
pole onto the stability boundary exactly where ``k L`` passes through ``-1``: at a *phase
crossing* (``L`` real and negative) with ``k = 1/|L|``.  So the gain may rise by the smallest
factor ``1/|L| > 1`` and fall by the largest factor ``1/|L| < 1`` over all phase crossings —
including the ends of the frequency axis, where ``L`` is always real: ``w = 0`` (``z = 1``), the
Nyquist frequency ``w = pi/T`` (``z = -1``) of a sampled loop, and ``w = inf`` of a biproper
continuous loop.  An open-loop unstable plant (the maglev) typically has its lower limit at
``w = 0``: ``python-control``'s ``stability_margins`` reports one gain margin and does not say
which way it points, which is why the both-ways margins are computed here (the comparison with
``control.stability_margins`` and with a closed-loop pole count over a gain grid is in
``tests/test_margins.py``).

Phase margin: ``angle L + 180 deg`` at the gain crossover (``|L| = 1``) nearest to ``-1``; delay
margin: the smallest ``(angle L + pi mod 2 pi)/w`` over the gain crossovers, in seconds for
continuous and sampled loops alike.

Frequencies are rad/s; ``L`` is evaluated at ``jw`` or ``e^{jwT}``.  Crossings are located on the
grid and interpolated linearly; with ``evaluate`` (one loop) they are polished by root finding.
The grid is evaluated as whole arrays and the crossings of all ``N`` loops are picked at once;
only the polish evaluates single frequencies.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

_INF = math.inf


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one loop (``inf``: no limit that way; ``nan``: no such crossover)."""

    gain_margin_up_db: float  # 20 log10 of the factor the gain may rise by
    gain_margin_down_db: float  # 20 log10 of the factor the gain may fall by
    phase_margin_deg: float
    delay_margin: float  # s
    gain_crossover: float  # rad/s of the phase margin (|L| = 1)
    phase_crossover_up: float  # rad/s where the upward limit is met (0, pi/T or inf possible)
    phase_crossover_down: float  # rad/s where the downward limit is met

    @property
    def gain_factor_up(self) -> float:
        return 10 ** (self.gain_margin_up_db / 20)

    @property
    def gain_factor_down(self) -> float:
        """The factor (``< 1``) the gain may be multiplied by before stability is lost."""
        return 10 ** (-self.gain_margin_down_db / 20)


@dataclass(frozen=True)
class MarginArrays:
    """:class:`LoopMargins` of ``N`` loops as ``(N,)`` arrays (field for field)."""

    gain_margin_up_db: np.ndarray
    gain_margin_down_db: np.ndarray
    phase_margin_deg: np.ndarray
    delay_margin: np.ndarray
    gain_crossover: np.ndarray
    phase_crossover_up: np.ndarray
    phase_crossover_down: np.ndarray

    def row(self, i: int = 0) -> LoopMargins:
        return LoopMargins(*(float(getattr(self, f)[i]) for f in self.__dataclass_fields__))


def _wrap_pi(a):
    """Angles into ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def _crossings(f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(row, k, a)``: ``f`` changes sign (or is zero) between columns ``k`` and ``k + 1``."""
    s, fin = np.sign(f), np.isfinite(f)
    hit = s[:, :-1] != s[:, 1:]
    hit |= s[:, :-1] == 0
    hit &= fin[:, :-1]
    hit &= fin[:, 1:]
    i, k = np.divmod(np.flatnonzero(hit), hit.shape[1])  # np.nonzero's order, faster in 1-D
    with np.errstate(all="ignore"):
        d = f[i, k] - f[i, k + 1]
        a = np.where(d != 0, f[i, k] / np.where(d != 0, d, 1.0), 0.0)
    return i, k, np.clip(a, 0.0, 1.0)


def _polish(evaluate, part, w0: float, w1: float, guess: float) -> float:
    """Root of ``part(evaluate(w))`` in ``[w0, w1]`` (``guess`` when no bracket)."""
    if not (math.isfinite(w0) and math.isfinite(w1)):
        return guess
    f0, f1 = part(evaluate(w0)), part(evaluate(w1))
    if not (np.isfinite(f0) and np.isfinite(f1)) or f0 * f1 > 0 or f0 == 0 or f1 == 0:
        return guess
    return bracketed_root(lambda x: part(evaluate(x)), w0, f0, w1, f1)


def bracketed_root(f, a: float, fa: float, b: float, fb: float) -> float:
    """A bracketed root by the Illinois variant of regula falsi, to ``1e-13`` relative.

    Written here rather than ``scipy.optimize.brentq`` because importing ``scipy.optimize`` costs
    about 0.14 s on a design that needs nothing else from it (every design document carries
    margins); Illinois keeps the bracket and converges superlinearly on these smooth crossings.

    >>> round(bracketed_root(lambda x: x * x - 2.0, 1.0, -1.0, 2.0, 2.0), 13)
    1.4142135623731
    """
    side, previous = 0, math.inf
    c = 0.5 * (a + b)
    for _ in range(200):
        c = b - fb * (b - a) / (fb - fa)
        if not a < c < b:  # rounding left the bracket: bisect
            c = 0.5 * (a + b)
        fc = f(c)
        if fc == 0 or not np.isfinite(fc) or abs(c - previous) <= 1e-14 + 1e-13 * abs(c):
            return float(c)
        previous = c
        if (fc > 0) == (fb > 0):  # the root is in [a, c]: b moves, a is kept
            b, fb = c, fc
            if side == 1:
                fa *= 0.5
            side = 1
        else:  # the root is in [c, b]
            a, fa = c, fc
            if side == -1:
                fb *= 0.5
            side = -1
    return float(c)


def response_margins(
    w: np.ndarray,
    L: np.ndarray,
    dt: float | None = None,
    evaluate: Callable[[float], complex] | None = None,
) -> MarginArrays:
    """Margins of ``N`` loops from their responses ``L (N, len(w))`` on an ascending grid ``w``.

    Columns where ``w`` is ``0``, ``pi/dt`` or ``inf`` are the ends of the axis: ``L`` is real
    there (its imaginary part is set to zero), so a negative value is a phase crossing.
    ``evaluate(w) -> L`` (one loop only) polishes each crossing by root finding.

    Examples
    --------
    ``L = 4/(s + 1)^3``: the gain may double (``|L| = 1/2`` at 180 deg), never fall:

    >>> w = np.concatenate([[0.0], np.logspace(-2, 2, 4000)])
    >>> m = response_margins(w, (4 / (1j * w + 1) ** 3)[None]).row()
    >>> round(m.gain_margin_up_db, 2), m.gain_margin_down_db, round(m.phase_margin_deg, 1)
    (6.02, inf, 27.1)

    An unstable plant ``L = 3/(s - 1)``: stable for ``k > 1/3`` (the limit is met at ``w = 0``):

    >>> m = response_margins(w, (3 / (1j * w - 1))[None]).row()
    >>> round(m.gain_factor_down, 4), m.phase_crossover_down, m.gain_margin_up_db
    (0.3333, 0.0, inf)
    """
    w = np.asarray(w, dtype=float)
    L = np.array(L, dtype=complex, ndmin=2)
    ends = (w == 0) | np.isinf(w)
    if dt:
        ends |= np.isclose(w, math.pi / dt, rtol=1e-12, atol=0)
    L[:, ends] = L[:, ends].real
    L[~np.isfinite(L)] = np.nan
    up, wup, down, wdown = _gain_limits(w, L, evaluate)
    pm, dm, wgc = _phase_limits(w, L, evaluate)
    return MarginArrays(up, down, pm, dm, wgc, wup, wdown)


def _between(w: np.ndarray, k: np.ndarray, a: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        step = np.where(a > 0, a * (w[k + 1] - w[k]), 0.0)
    return np.where(a >= 1, w[k + 1], w[k] + step)


def _first_min(rows: np.ndarray, key: np.ndarray, N: int) -> np.ndarray:
    """Per row, the position (in ``rows``/``key``) of the row's smallest key, the earliest of
    equal keys (what a loop keeping the first strictly smaller value picks); ``-1``: none."""
    best = np.full(N, -1)
    if rows.size:
        order = np.lexsort((key, rows))  # by row, then key; lexsort is stable
        r = rows[order]
        first = np.r_[True, r[1:] != r[:-1]]
        best[r[first]] = order[first]
    return best


def _gain_limits(w, L, evaluate):
    """``(up, wup, down, wdown)``: the nearest phase crossing each way, every row at once."""
    N = L.shape[0]
    i, k, a = _crossings(L.imag)
    x = _between(w, k, a)
    lo, hi = L[i, k].real, L[i, k + 1].real
    value = np.where(a < 1, lo + a * (hi - lo), hi)
    if evaluate is not None:  # one loop: polish the crossings strictly between grid points
        for j in np.nonzero((a > 0) & (a < 1))[0]:
            x[j] = _polish(evaluate, lambda v: complex(v).imag, w[k[j]], w[k[j] + 1], x[j])
            value[j] = complex(evaluate(x[j])).real
    neg = np.nonzero(value < 0)[0]
    i, x = i[neg], x[neg]
    # math.log10, not numpy's: numpy's differs in the last bit for about 1 % of arguments, and
    # these figures are printed in full; the negative crossings are a few per loop
    db = np.array([-20 * math.log10(-v) for v in value[neg].tolist()], dtype=float)
    limits = []
    for side, key in ((db >= 0, db), (db < 0, -db)):  # 20 log10 of the factor 1/|L|
        sel = np.nonzero(side)[0]
        best = _first_min(i[sel], key[sel], N)
        has = best >= 0
        lim, at = np.full(N, _INF), np.full(N, np.nan)
        lim[has], at[has] = key[sel][best[has]], x[sel][best[has]]
        limits += [lim, at]
    return tuple(limits)


def _phase_limits(w, L, evaluate):
    """``(pm, dm, wgc)``: the gain crossover nearest to ``-1`` and the delay margin, every row."""
    N = L.shape[0]
    with np.errstate(all="ignore"):
        lm = np.log(np.abs(L))
    i, k, a = _crossings(lm)
    x = _between(w, k, a)
    value = L[i, k] + a * (L[i, k + 1] - L[i, k])
    if evaluate is not None:  # one loop: polish the crossings strictly between grid points
        for j in np.nonzero((a > 0) & (a < 1))[0]:
            lg = lambda v: math.log(abs(complex(v)))  # noqa: E731
            x[j] = _polish(evaluate, lg, w[k[j]], w[k[j] + 1], x[j])
            value[j] = complex(evaluate(x[j]))
    keep = np.nonzero(np.isfinite(x) & (x > 0))[0]
    i, x, value = i[keep], x[keep], value[keep]
    margin = _wrap_pi(np.angle(value) + math.pi)
    deg = np.degrees(margin)
    pm, dm, wgc = np.full(N, _INF), np.full(N, _INF), np.full(N, np.nan)
    best = _first_min(i, np.abs(deg), N)
    has = best >= 0
    pm[has], wgc[has] = deg[best[has]], x[best[has]]
    np.minimum.at(dm, i, np.mod(margin, 2 * math.pi) / x)
    return pm, dm, wgc


def frequency_grid(poles: np.ndarray, dt: float | None, count: int = 600) -> np.ndarray:
    """``0``, a log grid covering the poles' (s-plane) magnitudes and, when sampled, ``pi/T``.

    Examples
    --------
    >>> g = frequency_grid(np.array([-2.0, -50.0]), None, 5)
    >>> float(g[0]), round(float(g[1]), 3), round(float(g[-1]), 1)
    (0.0, 0.02, 5000.0)
    >>> float(frequency_grid(np.array([0.5]), 0.01, 5)[-1]) == math.pi / 0.01
    True
    """
    p = np.asarray(poles, dtype=complex).ravel()
    if dt:
        p = np.log(np.where(np.abs(p) > 0, p, 1e-12)) / dt
    mags = np.abs(p[np.isfinite(p)])
    mags = mags[mags > 1e-9]
    lo = max(float(np.min(mags)) / 100 if mags.size else 0.01, 1e-4)
    hi = float(np.max(mags)) * 100 if mags.size else 1e4
    if dt:
        hi = min(hi, math.pi / dt * 0.999)
    grid = [[0.0], np.logspace(math.log10(lo), math.log10(hi), count)]
    if dt:
        grid.append([math.pi / dt])
    return np.concatenate(grid)


def tf_response(tf, w: np.ndarray) -> np.ndarray:
    """``L(jw)`` (or ``L(e^{jwT})``) of a :class:`~maglev_design.lti.TransferFunction` on an array ``w``.

    One Horner pass (``numpy.polyval``) over the whole array: elementwise the same operations as
    evaluating one frequency at a time, so the values are bit for bit those of a per-point loop
    (tested, with python-control's frequency response as the second route).

    >>> from maglev_design.lti import TransferFunction
    >>> complex(tf_response(TransferFunction((2.0,), (1.0, 1.0, 0.0)), np.array([1.0]))[0])
    (-1-1j)
    """
    num, den = np.asarray(tf.num, float), np.asarray(tf.den, float)
    w = np.asarray(w, dtype=float)
    v = np.exp(1j * w * tf.dt) if tf.dt else 1j * w
    with np.errstate(all="ignore"):
        return np.polyval(num, v) / np.polyval(den, v)


def tf_margins(tf) -> LoopMargins:
    """Margins of the loop ``1 + tf = 0`` (a :class:`~maglev_design.lti.TransferFunction`).

    The response is evaluated on the whole 4000-point grid at once (:func:`tf_response`); only the
    crossings' polish evaluates single frequencies.

    Examples
    --------
    >>> from maglev_design.lti import TransferFunction
    >>> m = tf_margins(TransferFunction((2.0,), (1.0, 1.0, 0.0)))
    >>> round(m.phase_margin_deg, 2), round(m.gain_crossover, 4), m.gain_margin_up_db
    (38.67, 1.2496, inf)
    >>> m = tf_margins(TransferFunction((0.5,), (1.0, 0.2), dt=0.1))   # 0.5/(z + 0.2)
    >>> round(m.gain_factor_up, 6), round(m.phase_crossover_up, 4)     # z = -1: 0.5/0.8
    (1.6, 31.4159)
    """
    num, den = np.asarray(tf.num, float), np.asarray(tf.den, float)
    roots = np.concatenate([np.roots(den), np.roots(num) if num.size > 1 else []])
    w = frequency_grid(roots, tf.dt, 4000)

    def evaluate(x: float) -> complex:
        return complex(tf_response(tf, np.array([x]))[0])

    L = tf_response(tf, w)[None]
    if not tf.dt:
        n = np.trim_zeros(num, "f")
        lead = n[0] / den[0] if n.size == den.size else 0.0
        w, L = np.append(w, _INF), np.append(L, [[lead]], axis=1)
    return response_margins(w, L, tf.dt, evaluate).row()
