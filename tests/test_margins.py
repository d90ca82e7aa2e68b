"""The one margins function (issue 15): against python-control and against a closed-loop pole count.

Independent routes: ``control.stability_margins`` (phase margin, crossover, delay margin and,
for open-loop stable plants, the upward gain margin) and the closed-loop eigenvalues of
``Aol + k·Bol·Col`` over gain factors ``k`` just inside and just outside each reported limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from maglev_design.lti import TransferFunction
from maglev_design.margins import tf_margins, tf_response
from tests.sim_common import MLS_DESIGNS, ei_run, mls_run

control = pytest.importorskip("control")

# stable textbook-style loops (numerator, denominator, dt)
STABLE = [
    ((4.0,), (1.0, 3.0, 3.0, 1.0), None),  # 4/(s+1)^3: GM 6.02 dB, PM 27.1 deg
    ((10.0,), (1.0, 6.0, 5.0, 0.0), None),  # 10/(s(s+1)(s+5)): type 1
    ((50.0, 100.0), (1.0, 12.0, 30.0, 20.0, 0.0), None),  # a zero, type 1
    ((1.0,), (1.0, 2.0, 1.0, 0.0), None),  # 1/(s(s+1)^2): GM 2 (6.02 dB) at 1 rad/s
]


def _sampled(num, den, dt):
    d = control.sample_system(control.tf(num, den), dt, "zoh")
    return TransferFunction(tuple(d.num[0][0]), tuple(d.den[0][0]), dt)


def _cases():
    out = [TransferFunction(n, d, dt) for n, d, dt in STABLE]
    out += [_sampled(n, d, 0.05) for n, d, _ in STABLE[:2]]
    return out


def _closed_loop_stable(tf: TransferFunction, k: float) -> bool:
    char = np.polyadd(np.asarray(tf.den, float), k * np.asarray(tf.num, float))
    r = np.roots(char)
    return bool(np.all(np.abs(r) < 1)) if tf.dt else bool(np.all(r.real < 0))


@pytest.mark.parametrize("tf", _cases(), ids=lambda t: f"{t.num}/{t.den}@{t.dt}")
def test_stable_plants_agree_with_python_control(tf):
    gm, pm, _sm, _wpc, wgc, _wms = control.stability_margins(tf.to_control())
    m = tf_margins(tf)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)
    assert m.gain_crossover == pytest.approx(wgc, rel=1e-6)
    assert m.gain_margin_up_db == pytest.approx(20 * math.log10(gm), abs=1e-6)
    assert m.gain_margin_down_db == math.inf  # stable open loop: the gain may fall to zero
    # delay margin: python-control 0.10 returns none; the delay that rotates L(j wgc) onto -1
    assert m.delay_margin == pytest.approx(math.radians(pm) / wgc, rel=1e-6)


@pytest.mark.parametrize("tf", _cases(), ids=lambda t: f"{t.num}/{t.den}@{t.dt}")
def test_stable_plants_limit_matches_pole_count(tf):
    m = tf_margins(tf)
    k = m.gain_factor_up
    assert _closed_loop_stable(tf, 1.0)
    assert _closed_loop_stable(tf, k * 0.999) and not _closed_loop_stable(tf, k * 1.001)


@pytest.mark.parametrize("tf", _cases(), ids=lambda t: f"{t.num}/{t.den}@{t.dt}")
def test_grid_response_is_the_per_point_response(tf):
    """``tf_response`` on the whole grid at once: bit for bit the per-frequency Horner evaluation
    that tf_margins used before (so no margin moves), and python-control's response to 1e-12."""
    w = np.concatenate([[0.0], np.logspace(-3, 3, 1500)])
    if tf.dt:
        w = np.append(w[w < math.pi / tf.dt], math.pi / tf.dt)
    num, den = np.asarray(tf.num, float), np.asarray(tf.den, float)
    one = [complex(np.exp(1j * x * tf.dt)) if tf.dt else 1j * x for x in w]
    with np.errstate(all="ignore"):  # the pole of a type 1 loop at w = 0
        per_point = np.array([complex(np.polyval(num, v) / np.polyval(den, v)) for v in one])
    got = tf_response(tf, w)
    assert np.array_equal(got.view(float), per_point.view(float), equal_nan=True)
    x = np.exp(1j * w[1:] * tf.dt) if tf.dt else 1j * w[1:]  # w > 0 (python-control warns at 0)
    np.testing.assert_allclose(got[1:], tf.to_control()(x), rtol=1e-12)


def test_crossing_at_nyquist_frequency():
    """``0.5/(z + 0.2)``: ``L(-1) = 0.5/(-0.8)``, the only phase crossing, at ``w = pi/T``."""
    tf = TransferFunction((0.5,), (1.0, 0.2), dt=0.1)
    m = tf_margins(tf)
    assert m.phase_crossover_up == pytest.approx(math.pi / 0.1)
    assert m.gain_factor_up == pytest.approx(1.6)
    assert _closed_loop_stable(tf, 1.599) and not _closed_loop_stable(tf, 1.601)


def test_crossing_at_zero_frequency_of_an_unstable_plant():
    """``3(s + 2)/((s - 1)(s + 5))``: stable for ``k > 5/6`` (``L(0) = -6/5``), met at ``w = 0``."""
    tf = TransferFunction((3.0, 6.0), (1.0, 4.0, -5.0))
    m = tf_margins(tf)
    assert m.phase_crossover_down == 0.0
    assert m.gain_factor_down == pytest.approx(5 / 6)
    assert m.gain_margin_up_db == math.inf
    assert _closed_loop_stable(tf, 5 / 6 * 1.001) and not _closed_loop_stable(tf, 5 / 6 * 0.999)
    # python-control's single gain margin is the same limit, read as a factor below one
    assert control.stability_margins(tf.to_control())[0] == pytest.approx(5 / 6)


def _design_loops():
    from maglev_design.verify.plot_data import nominal_loop

    out = [(mls_run(), n) for n in MLS_DESIGNS]
    ei = ei_run()
    if ei is not None:
        out += [(ei, n) for n in ("analog_outer", "digital_outer")]
    return [(run, n, nominal_loop(run, n)) for run, n in out]


def _stable(loop, dt, k: float) -> bool:
    p = np.linalg.eigvals(loop.Aol[0] + k * loop.Bol[0] @ loop.Col[0])
    return bool(np.all(np.abs(p) < 1)) if dt else bool(np.all(p.real < 0))


@pytest.mark.parametrize("index", range(5))
def test_shipped_designs_limits_match_pole_count(index):
    from maglev_design.verify.plot_data import loop_margins

    loops = _design_loops()
    if index >= len(loops):
        pytest.skip("design not in the shipped spec")
    run, name, (_, law, loop) = loops[index]
    m = loop_margins(run, name)
    assert _stable(loop, law.dt, 1.0)
    limits = [f for f in (m.gain_factor_up, m.gain_factor_down) if 0 < f < math.inf]
    assert limits, name
    for f in limits:
        inside = f * (0.995 if f > 1 else 1.005)
        outside = f * (1.005 if f > 1 else 0.995)
        assert _stable(loop, law.dt, inside) and not _stable(loop, law.dt, outside), (name, f)
    # the phase margin agrees with python-control on the design's own loop (designs with a
    # controller transfer function around the bare plant; state feedback and cascades differ)
    result = run.designs[name]
    bare = run is mls_run() and result.controller is not None
    if bare and result.controller.dt == law.dt and not loop.dt:
        Lc = -result.feedback_sign * result.controller.to_control()
        Lc = Lc * run.nominal.linear.tf.to_control()
        assert m.phase_margin_deg == pytest.approx(control.stability_margins(Lc)[1], abs=1e-3)


def test_espe_pd_gain_may_fall_by_25_6_db():
    """Issue 15's done-when: the PD loop loses stability when the gain falls by 25.6 dB."""
    from maglev_design.verify.plot_data import loop_margins, nominal_loop

    run = mls_run()
    m = loop_margins(run, "pd")
    assert round(m.gain_margin_down_db, 1) == 25.6
    assert m.gain_factor_down == pytest.approx(0.0526, abs=5e-5)
    assert m.phase_crossover_down == 0.0 and m.gain_margin_up_db == math.inf
    _, law, loop = nominal_loop(run, "pd")
    ks = np.linspace(0.04, 0.07, 301)
    stable = np.array([_stable(loop, law.dt, k) for k in ks])
    edge = ks[np.argmax(stable)]  # first stable gain of the grid
    assert not stable[0] and stable[-1] and np.all(stable[ks > edge])
    assert edge == pytest.approx(m.gain_factor_down, abs=1e-4)


def test_sweep_rows_use_the_same_margins():
    from maglev_design.sim.sweep import parse_axis, run_sweep
    from maglev_design.verify.plot_data import loop_margins

    run = mls_run()
    m_kg = run.nominal.values["m"]
    res = run_sweep(run, "pd", [parse_axis(f"m={m_kg}kg..{m_kg}kg:1", run.spec)])
    m = loop_margins(run, "pd")
    assert res.gain_margin_down[0] == pytest.approx(m.gain_margin_down_db, abs=0.02)
    assert res.phase_margin[0] == pytest.approx(m.phase_margin_deg, abs=0.05)


def _control_loop_gain(Aol, Bol, Col, dt, w):
    """python-control's response of ``-Col (xI - Aol)^-1 Bol`` (the loop broken at the law output)."""
    sys = control.ss(Aol, Bol, -Col, np.zeros((1, 1)), dt if dt else 0)
    return np.asarray(sys(np.exp(1j * w * dt) if dt else 1j * w)).ravel()


@pytest.mark.parametrize("dt", [None, 0.002])
def test_loop_gain_kernel_against_python_control(dt):
    """``LinearLoop.loop_gain`` (a product of pole ratios, batched) against python-control's state
    space response, row by row, on random loops; a second call (cached poles) is the same."""
    from maglev_design.sim.linear_loop import LinearLoop

    rng = np.random.default_rng(7)
    N, nz = 6, 4
    Aol = rng.normal(size=(N, nz, nz)) * 30
    if dt:
        Aol = np.stack([np.eye(nz) + dt * a for a in Aol])
    Bol, Col = rng.normal(size=(N, nz, 1)), rng.normal(size=(N, 1, nz)) * 20
    A = Aol + Bol @ Col
    loop = LinearLoop(A, Bol, Bol * 0, Col, dt, Aol, Bol, Col)
    w = np.logspace(-1, 4, 700)
    if dt:
        w = w[w < math.pi / dt]
    got = loop.loop_gain(w)
    for n in range(N):
        want = _control_loop_gain(Aol[n], Bol[n], Col[n], dt, w)
        assert np.all(np.abs(got[n] - want) <= 1e-10 * (1 + np.abs(want))), n
    assert np.array_equal(loop.loop_gain(w), got)
    assert np.array_equal(loop.poles(), np.linalg.eigvals(A))


def test_loop_gain_of_the_shipped_designs_against_python_control():
    for _run, name, (_, law, loop) in _design_loops():
        w = np.logspace(-1, 3.4, 400)
        want = _control_loop_gain(loop.Aol[0], loop.Bol[0], loop.Col[0], law.dt, w)
        got = loop.loop_gain(w)[0]
        assert np.all(np.abs(got - want) <= 1e-9 * (1 + np.abs(want))), name


def _per_crossing_margins(w, L):
    """The rules of :mod:`maglev_design.margins` as a plain loop over rows and grid intervals
    (the form response_margins had before it was vectorised): the second route of the test below."""
    out = []
    for row in L:
        up = down = pm = dm = math.inf
        wup = wdown = wgc = math.nan
        for kk in range(len(w) - 1):
            f0, f1 = row[kk].imag, row[kk + 1].imag
            if np.isfinite(f0) and np.isfinite(f1) and (np.sign(f0) != np.sign(f1) or f0 == 0):
                a = float(np.clip(f0 / (f0 - f1), 0, 1)) if f0 != f1 else 0.0
                x = w[kk + 1] if a >= 1 else w[kk] + (a * (w[kk + 1] - w[kk]) if a > 0 else 0.0)
                v = (
                    row[kk + 1].real
                    if a >= 1
                    else row[kk].real + a * (row[kk + 1].real - row[kk].real)
                )
                if v < 0:
                    db = -20 * math.log10(-v)
                    if 0 <= db < up:
                        up, wup = db, x
                    elif db < 0 and -db < down:
                        down, wdown = -db, x
            with np.errstate(all="ignore"):
                g0, g1 = np.log(np.abs(row[kk])), np.log(np.abs(row[kk + 1]))
            if np.isfinite(g0) and np.isfinite(g1) and (np.sign(g0) != np.sign(g1) or g0 == 0):
                a = float(np.clip(g0 / (g0 - g1), 0, 1)) if g0 != g1 else 0.0
                x = w[kk + 1] if a >= 1 else w[kk] + (a * (w[kk + 1] - w[kk]) if a > 0 else 0.0)
                v = row[kk] + a * (row[kk + 1] - row[kk])
                if x > 0:
                    margin = (np.angle(v) + math.pi + math.pi) % (2 * math.pi) - math.pi
                    margin = math.pi if margin == -math.pi else margin
                    if abs(math.degrees(margin)) < abs(pm):
                        pm, wgc = math.degrees(margin), x
                    dm = min(dm, (margin % (2 * math.pi)) / x)
        out.append((up, down, pm, dm, wgc, wup, wdown))
    return np.array(out).T


@pytest.mark.parametrize("dt", [None, 0.01])
def test_batched_margins_equal_a_loop_over_crossings(dt):
    """``response_margins`` on 60 random loops at once against the per-crossing loop above."""
    from maglev_design.margins import frequency_grid, response_margins

    rng = np.random.default_rng(11)
    N, nz = 60, 4
    w = frequency_grid(rng.normal(size=nz) * 40, dt, 300)
    x = np.exp(1j * w * dt) if dt else 1j * w
    p = rng.normal(size=(N, nz)) * 40 + 1j * rng.normal(size=(N, nz)) * 40
    z = rng.normal(size=(N, nz - 1)) * 40
    k = 10 ** rng.uniform(0, 3, size=(N, 1))
    if dt:  # the same loops mapped to the z-plane
        p, z, k = np.exp(p * dt), np.exp(z * dt), k / 1e3
    L = (
        k
        * np.prod(x[None, :, None] - z[:, None, :], -1)
        / np.prod(x[None, :, None] - p[:, None, :], -1)
    )
    L[:, w == 0] = L[:, w == 0].real
    if dt:
        L[:, -1] = L[:, -1].real
    m = response_margins(w, L, dt)
    got = [getattr(m, f) for f in ("gain_margin_up_db", "gain_margin_down_db", "phase_margin_deg")]
    got += [m.delay_margin, m.gain_crossover, m.phase_crossover_up, m.phase_crossover_down]
    want = _per_crossing_margins(w, L)
    assert np.isfinite(want[0]).sum() > 2 and np.isfinite(want[1]).sum() > 2  # both ways occur
    assert np.isfinite(want[2]).sum() > 10
    for g, r in zip(got, want, strict=True):
        np.testing.assert_allclose(g, r, rtol=1e-13, atol=0)


def test_loop_gain_kernel_against_a_40_digit_reference():
    """Where ``|L|`` is small (``L = ratio - 1`` cancels), the pole-ratio product keeps 12 digits
    of ``L`` itself, against mpmath at 40 digits with the same poles (the sum-of-logs form it
    replaced is off by 2.1e-11 relative here and would fail)."""
    mpmath = pytest.importorskip("mpmath")
    from maglev_design.sim.linear_loop import LinearLoop

    rng = np.random.default_rng(0)
    N, nz = 3, 5
    Aol = rng.normal(size=(N, nz, nz)) * 100
    Bol, Col = rng.normal(size=(N, nz, 1)), rng.normal(size=(N, 1, nz)) * 50
    loop = LinearLoop(Aol + Bol @ Col, Bol, Bol * 0, Col, None, Aol, Bol, Col)
    w = np.logspace(-1, 5, 120)
    got = loop.loop_gain(w)
    p_cl, p_ol = np.linalg.eigvals(loop.A), np.linalg.eigvals(Aol)
    ref = np.empty_like(got)
    with mpmath.workdps(40):
        for n in range(N):
            for j, x in enumerate(w):
                s, r = mpmath.mpc(0, x), mpmath.mpf(1)
                for a, b in zip(p_cl[n], p_ol[n], strict=True):
                    r *= (s - mpmath.mpc(a)) / (s - mpmath.mpc(b))
                ref[n, j] = complex(r - 1)
    assert np.min(np.abs(ref)) < 1e-3  # the loop gain does get small on this grid
    assert np.max(np.abs(got - ref) / np.abs(ref)) < 2e-12  # measured 6.9e-13
