"""The modal step figures from the decisive samples only (issue 17) equal the whole grid's.

``synthesis/step_figures.modal_step_figures`` used to evaluate the modal solution on every one of
its 40 001 samples; it now computes the samples that can decide the figures (the largest sample,
the last one outside the band) and rules the others out with a bound.  The whole-grid algorithm
as it was is written out below (``whole_grid_figures``); the figures must be equal, bit for bit,
on random loops (continuous and discrete, feed-through, poles at z = 0 and on the negative real
axis, lightly damped pairs) and on every loop the E-I designs evaluate.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from maglev_design.analysis import is_stable, step_figures
from maglev_design.laws.common import StepFigures
from maglev_design.lti import TransferFunction
from maglev_design.synthesis import step_figures as sf

ROOT = Path(__file__).resolve().parent.parent


def whole_grid_figures(T: TransferFunction, band: float = 0.02, points: int = 40001):
    """``modal_step_figures`` as it was before issue 17's decisive samples: every sample."""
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
    num = np.asarray(T.num)
    if T.dt is None:
        final = float(np.polyval(num, 0.0) / np.polyval(T.den, 0.0))
        slowest = max(float(np.min(-poles.real)), 1e-9)
        t_end = 1.5 * -math.log(band / 10) / slowest
        t = np.linspace(0.0, t_end, points)
        res = np.polyval(num, poles) / (poles * np.polyval(dD, poles))
        y = final + np.real(np.exp(np.outer(t, poles)) @ res)
        if len(num) == len(T.den):
            y[0] = 0.0
    else:
        final = float(np.polyval(num, 1.0) / np.polyval(T.den, 1.0))
        slowest = max(float(np.min(-np.log(np.abs(poles) + 1e-300))) / T.dt, 1e-9)
        n = max(int(math.ceil(1.5 * -math.log(band / 10) / slowest / T.dt)), 10)
        k = np.arange(n + 1) if n < points else np.unique(np.round(np.linspace(0, n, points)))
        res = np.polyval(num, poles) / ((poles - 1) * np.polyval(dD, poles))
        y = final + np.real(np.power.outer(poles, k).T @ res)
        t = k * T.dt
    if final == 0:
        return None
    err = np.abs(y - final) > band * abs(final)
    idx = np.nonzero(err)[0]
    settling = float(t[min(idx[-1] + 1, len(t) - 1)]) if idx.size else 0.0
    peak = float(np.max(y * np.sign(final)))
    overshoot = max(0.0, (peak - abs(final)) / abs(final))
    return StepFigures(overshoot=overshoot, settling_time=settling, steady_state=final, peak=peak)


def random_loop(rng, discrete: bool) -> TransferFunction:
    """A stable loop: real poles and pairs from 0.1 to 3000 rad/s, damping down to 0.001."""
    poles: list[complex] = []
    order = int(rng.integers(1, 10))
    while len(poles) < order:
        w = 10 ** rng.uniform(-1, 3.5)
        if rng.random() < 0.5 or len(poles) == order - 1:
            poles.append(-w)
        else:
            z = 10 ** rng.uniform(-3, 0)
            wd = w * math.sqrt(max(1 - z * z, 0.0))
            poles += [complex(-z * w, wd), complex(-z * w, -wd)]
    p = np.array(poles)
    m = int(rng.integers(0, len(p) + 1))  # m == len(p): a direct feed-through
    zeros = -(10 ** rng.uniform(-1, 3.5, m)) * rng.choice([-1, 1], m)
    dt = None
    if discrete:
        dt = float(10 ** rng.uniform(-4, -2))
        p = np.exp(p * dt)
        if rng.random() < 0.15:
            p[0] = 0.0  # a pole at z = 0: acts at n = 0 only
        if rng.random() < 0.15:
            p[-1] = -abs(p[-1])  # a real pole on the negative axis (ringing at Nyquist)
        zeros = np.exp(zeros * dt)
    num = np.atleast_1d(np.real(np.poly(zeros))) * 10 ** rng.uniform(-3, 3) * rng.choice([-1, 1])
    return TransferFunction(tuple(num), tuple(np.real(np.poly(p))), dt)


def grid_of(T: TransferFunction, band: float = 0.02, points: int = 40001) -> sf._ModalGrid:
    T = T.monic()
    return sf._ModalGrid(T, np.roots(T.den), np.polyder(np.asarray(T.den)), band, points)


@pytest.mark.parametrize("discrete", [False, True])
def test_the_decisive_samples_give_the_whole_grids_figures(discrete):
    rng = np.random.default_rng(1700 + discrete)
    computed = compared = 0
    for _ in range(60):
        T = random_loop(rng, discrete)
        band = float(rng.choice([0.01, 0.02, 0.05]))
        ref = whole_grid_figures(T, band)
        assert sf.modal_step_figures(T, band) == ref, (T, band)
        compared += ref is not None
    assert compared >= 40  # a discrete polynomial with poles crowding z = 1 may root unstable
    # fewer grid points also take the decisive route (the threshold is 4 * 16 * 16 samples)
    for points in (1024, 1500, 5003):
        for _ in range(5):
            T = random_loop(rng, discrete)
            assert sf.modal_step_figures(T, 0.02, points) == whole_grid_figures(T, 0.02, points)
            computed += 1
    assert computed == 15


def test_the_decisive_samples_are_few_on_the_e_i_loops(monkeypatch):
    """Every loop the E-I designs evaluate: the same figures, from a small part of the grid."""
    from maglev_design.pipeline import run
    from maglev_design.spec.load import load_spec

    rows, calls = [], []
    real_values = sf._ModalGrid.values
    real_figures = sf.modal_step_figures

    def values(self, idx):
        rows.append(len(idx))
        return real_values(self, idx)

    def figures(T, band=0.02, points=40001):
        out = real_figures(T, band, points)
        calls.append((T, band, points, out))
        return out

    monkeypatch.setattr(sf._ModalGrid, "values", values)
    monkeypatch.setattr(sf, "modal_step_figures", figures)
    monkeypatch.setattr(sf, "_MEMO", sf.OrderedDict())
    run(load_spec(ROOT / "specs" / "ei_levitator.yaml"))
    assert len(calls) >= 40
    for T, band, points, out in calls:
        assert out == whole_grid_figures(T, band, points), T
    grid = sum(grid_of(T, band, points).n for T, band, points, _ in calls)
    assert sum(rows) < 0.15 * grid


def test_gathered_rows_have_the_whole_grids_values():
    """The aligned runs of ``_rows`` get each row's value bit for bit (the BLAS kernel's groups)."""
    rng = np.random.default_rng(4)
    checked = 0
    for trial in range(40):
        T = random_loop(rng, discrete=trial % 2 == 1)
        if not is_stable(np.roots(T.den), T.dt):
            continue  # only stable loops are sampled
        g = grid_of(T)
        checked += 1
        N = g.n
        whole = g.values(np.arange(N))
        end = max(N - N % 4 - 4, 0)
        starts = np.unique(rng.integers(0, max(end // 4, 1), 20)) * 4
        for length in (4, 16):
            rows = sf._rows(starts[starts + length <= end], length, N, end)
            assert np.array_equal(g.values(rows), whole[rows])
    assert checked >= 30


def test_a_long_discrete_grid_keeps_numpys_unique_samples():
    """A slow discrete loop (more samples than ``points``): the grid is ``np.unique`` of the
    rounded ``linspace``, as it was, without importing ``numpy.ma``."""
    T = TransferFunction((1e-5,), (1.0, -0.99999), 1e-3)  # z = 0.99999: ~4.6e6 samples to settle
    g = grid_of(T, 0.02, 40001)
    n = int(g.k[-1])
    assert n > 40001 and g.n == 40001
    assert np.array_equal(g.k, np.unique(np.round(np.linspace(0, n, 40001))))
    assert sf.modal_step_figures(T) == whole_grid_figures(T)
