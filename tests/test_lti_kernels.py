"""The numpy kernels a design runs instead of python-control / scipy (issue 17), each checked
against the library it replaces (the second route) and against closed forms."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maglev_design.analysis import step_figures, step_response
from maglev_design.discretize import discretize
from maglev_design.lti import StateSpace, TransferFunction, expm, ss2tf, tf2ss, zoh_tf
from maglev_design.synthesis.statefeedback.placement import gains_ackermann

ROOT = Path(__file__).resolve().parent.parent
RNG = np.random.default_rng(17)


def _random_matrices(count: int):
    for _ in range(count):
        n = int(RNG.integers(1, 7))
        yield RNG.normal(size=(n, n)) * 10.0 ** RNG.uniform(-3, 1.5)


@pytest.mark.parametrize("A", list(_random_matrices(40)))
def test_expm_agrees_with_scipy(A):
    from scipy.linalg import expm as scipy_expm

    ref = scipy_expm(A)
    assert np.allclose(expm(A), ref, rtol=1e-11, atol=1e-13 * np.max(np.abs(ref)))


def test_expm_closed_forms():
    # a rotation, a nilpotent block and a companion matrix with large entries (the MLS plant's
    # ZOH block: a norm of 45 before balancing)
    t = 0.7
    assert np.allclose(
        expm([[0.0, t], [-t, 0.0]]),
        [[math.cos(t), math.sin(t)], [-math.sin(t), math.cos(t)]],
        rtol=0,
        atol=2e-16,
    )
    nilpotent = expm([[0.0, 3.0], [0.0, 0.0]])
    assert np.allclose(nilpotent, [[1.0, 3.0], [0.0, 1.0]], rtol=0, atol=1e-15)
    A = np.array([[-31.07, 1458.6, 45316.9], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]) * 1e-3
    import mpmath

    with mpmath.workdps(40):  # the exponential to 40 digits, rounded once
        exact = np.array(mpmath.expm(mpmath.matrix(A.tolist())).tolist(), dtype=float)
    assert np.allclose(expm(A), exact, rtol=1e-15, atol=0)


def _random_tf(order: int, proper: bool = True) -> TransferFunction:
    poles = -RNG.uniform(-80.0, 300.0, size=order)
    zeros = -RNG.uniform(-50.0, 300.0, size=int(RNG.integers(0, order + (0 if proper else 1))))
    return TransferFunction.from_zpk(zeros, poles, RNG.uniform(0.1, 1e4))


@pytest.mark.parametrize("seed", range(30))
def test_zoh_agrees_with_python_control(seed):
    import control

    tf = _random_tf(int(RNG.integers(1, 5)))
    dt = 10 ** RNG.uniform(-4, -2)
    ours = zoh_tf(tf, dt)
    ref = TransferFunction.from_control(control.sample_system(tf.to_control(), dt, "zoh"))
    assert len(ours.num) == len(ref.num) and len(ours.den) == len(ref.den)
    scale = max(abs(c) for c in ref.num + ref.den)
    assert np.allclose(ours.num, ref.num, rtol=0, atol=1e-8 * scale)
    assert np.allclose(ours.den, ref.den, rtol=1e-12, atol=1e-13)


def test_tf2ss_ss2tf_match_scipy_signal():
    from scipy.signal import ss2tf as sp_ss2tf
    from scipy.signal import tf2ss as sp_tf2ss

    for _ in range(20):
        tf = _random_tf(int(RNG.integers(1, 6)))
        ours, ref = tf2ss(tf.num, tf.den), sp_tf2ss(tf.num, tf.den)
        for a, b in zip(ours, ref, strict=True):
            assert np.array_equal(a, b)
        num, den = ss2tf(*ours)
        ref_num, ref_den = sp_ss2tf(*ref)
        assert np.array_equal(num, ref_num[0]) and np.array_equal(den, ref_den)


def test_state_space_transfer_function_matches_python_control():
    import control

    A = [[0.0, 1.0, 0.0], [2180.0, 0.0, -19.6], [0.0, 0.0, -70.0]]
    B, C, D = [[0.0], [0.0], [1.0]], [[1.0, 0.0, 0.0]], [[0.0]]
    ref = TransferFunction.from_control(control.ss2tf(control.ss(A, B, C, D)))
    ours = StateSpace(A, B, C, D).transfer_function()
    assert np.allclose(ours.num, ref.num, rtol=1e-12) and ours.den == ref.den


@pytest.mark.parametrize("seed", range(25))
def test_ackermann_is_python_control_acker(seed):
    import control

    n = int(RNG.integers(2, 6))
    A, B = RNG.normal(size=(n, n)) * 30, RNG.normal(size=(n, 1))
    poles = -RNG.uniform(1.0, 60.0, size=n)
    ours = gains_ackermann(A, B, poles)
    assert np.array_equal(ours.ravel(), np.asarray(control.acker(A, B, poles), float).ravel())
    assert np.allclose(np.sort(np.linalg.eigvals(A - B @ ours).real), np.sort(poles), rtol=1e-6)


def _control_figures(sys_c, band=0.02):
    """The route step_figures took before issue 17: python-control on the same grid."""
    import control

    from maglev_design.analysis import _default_horizon

    dt = float(sys_c.dt) if sys_c.dt else None
    t_end = _default_horizon(control.poles(sys_c), dt, band)
    T = np.arange(max(math.ceil(t_end / dt), 10) + 1) * dt if dt else np.linspace(0.0, t_end, 20001)
    resp = control.step_response(sys_c, T)
    final = float(np.real(control.dcgain(sys_c)))
    info = control.step_info(resp.outputs, T, yfinal=final, SettlingTimeThreshold=band)
    return info, final, np.asarray(resp.outputs), T


def _random_loop(discrete: bool) -> TransferFunction:
    n = int(RNG.integers(1, 5))
    p = -RNG.uniform(0.5, 50.0, size=n) + 0j
    if n >= 2 and RNG.random() < 0.6:
        p[0] = complex(-RNG.uniform(1, 20), RNG.uniform(10, 300))
        p[1] = p[0].conjugate()
    zeros = -RNG.uniform(-5, 60, size=int(RNG.integers(0, n)))
    tf = TransferFunction.from_zpk(zeros, p, float(np.real(np.prod(-p))) * RNG.uniform(0.5, 2))
    return discretize(tf, 1e-3, "matched") if discrete else tf


@pytest.mark.parametrize("discrete", [False, True])
def test_step_figures_agree_with_python_control(discrete):
    for _ in range(40):
        tf = _random_loop(discrete)
        info, final, y_ref, T = _control_figures(tf.to_control())
        ours = step_figures(tf)
        y = step_response(tf, T)
        assert np.allclose(y, y_ref, rtol=0, atol=1e-8 * max(1.0, np.max(np.abs(y_ref))))
        assert ours.steady_state == final
        assert ours.overshoot == pytest.approx(info["Overshoot"] / 100, rel=1e-7, abs=1e-12)
        assert ours.peak == pytest.approx(info["Peak"], rel=1e-9)
        step = T[1] - T[0]
        assert abs(ours.settling_time - info["SettlingTime"]) <= step * 1.0001
        # a python-control system is accepted too (the tests' second route)
        assert step_figures(tf.to_control()) == ours


def test_step_figures_of_a_second_order_loop_match_the_closed_form():
    # 100 / (s^2 + 2 s + 100): zeta = 0.1, wn = 10; overshoot exp(-pi zeta / sqrt(1 - zeta^2))
    zeta, wn = 0.1, 10.0
    f = step_figures(TransferFunction((wn**2,), (1.0, 2 * zeta * wn, wn**2)))
    wd = wn * math.sqrt(1 - zeta**2)
    # sampled on 20 001 points over 9.3 s: the grid misses the true peak by at most
    # y''(t_p) h^2 / 8 = wn^2 1.73 (4.7e-4 s)^2 / 8 = 4.7e-6
    exact = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert exact - 4.7e-6 <= f.overshoot <= exact
    assert f.peak == pytest.approx(1 + f.overshoot, rel=1e-12)
    # the 2 % envelope bound exp(-zeta wn t) / sqrt(1 - zeta^2) = 0.02 bounds the settling time
    assert f.settling_time <= -math.log(0.02 * math.sqrt(1 - zeta**2)) / (zeta * wn)
    assert f.settling_time > math.pi / wd


def test_discrete_step_response_is_the_difference_equation():
    # y[k] = 0.5 y[k-1] + 0.5 u[k-1]: 0, 0.5, 0.75, 0.875, ...
    y = step_response(TransferFunction((0.5,), (1.0, -0.5), dt=0.1), np.arange(6) * 0.1)
    assert y.tolist() == [0.0, 0.5, 0.75, 0.875, 0.9375, 0.96875]


def test_console_entry_point_keeps_blas_single_threaded(monkeypatch):
    from maglev_design.cli import app as app_module

    monkeypatch.setattr(app_module, "app", lambda: None)
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # a user's choice wins
    app_module.main()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
    assert os.environ["OMP_NUM_THREADS"] == "3"


DESIGN_SCRIPT = """
import json, sys
from pathlib import Path
from maglev_design.cli.design import compute_document
doc = compute_document(Path("specs/inteco_mls.yaml"), ("x10=7.7 mm",), ())
heavy = sorted(m for m in ("control", "scipy.signal", "matplotlib", "scipy.linalg",
                           "scipy.optimize", "scipy.special") if m in sys.modules)
print(json.dumps({"heavy": heavy, "designs": sorted(doc["designs"]),
                  "errors": sorted(k for k, d in doc["designs"].items() if "error" in d)}))
"""


def test_a_design_imports_neither_python_control_nor_scipy_signal_nor_matplotlib(tmp_path):
    """Structural (not timed): a plain MLS design never imports the heavy libraries (nor
    scipy.linalg/optimize/special: numpy does the ZOH, the step figures and the fits)."""
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(tmp_path)}
    run = subprocess.run(
        [sys.executable, "-c", DESIGN_SCRIPT],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    found = json.loads(run.stdout.strip().splitlines()[-1])
    assert found["heavy"] == []
    assert {"pd", "pid", "state_feedback"} <= set(found["designs"])
    assert found["errors"] == []


def test_state_space_zoh_agrees_with_python_control_c2d():
    from maglev_design.synthesis.statefeedback.tracking import zoh_state_space

    # the ESPE plant's linear model at x1 = 8 mm (digest: a21 = 1458.6, a23 = -68.8819)
    plant = StateSpace(
        [[0.0, 1.0, 0.0], [1458.6, 0.0, -68.8819], [0.0, 0.0, -31.07]],
        [[0.0], [0.0], [76.0]],
        [[1.0, 0.0, 0.0]],
        [[0.0]],
    )
    for dt in (1e-3, 2e-3, 5e-3):
        ours = zoh_state_space(plant, dt)
        ref = zoh_state_space(plant, dt, method="control")
        for a, b in zip(ours.arrays(), ref.arrays(), strict=True):
            assert np.allclose(a, b, rtol=1e-13, atol=1e-16)


CLI_SCRIPT = """
import atexit, sys
heavy = ("pydantic", "control", "scipy.signal", "scipy.linalg", "matplotlib")
atexit.register(lambda: print("HEAVY", *sorted(m for m in heavy if m in sys.modules)))
sys.argv = ["maglev", "design", "specs/inteco_mls.yaml", "--json", "--set", "x10=7.7 mm"]
from maglev_design.cli.app import main
main()
"""


def test_the_design_command_imports_no_pydantic_nor_the_heavy_libraries(tmp_path):
    """Structural (not timed): the whole ``maglev design`` command, option parsing included,
    imports no pydantic (typer 0.29 converted every option through it, about 0.1 s a command) and
    none of the heavy libraries."""
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(tmp_path)}
    run = subprocess.run(
        [sys.executable, "-c", CLI_SCRIPT], cwd=ROOT, env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr[-400:]
    assert json.loads(run.stdout[: run.stdout.rindex("HEAVY")])["designs"]
    assert run.stdout.strip().splitlines()[-1] == "HEAVY"
