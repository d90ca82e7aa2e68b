"""End to end: the ESPE designs of issue 3/4 from specs/inteco_mls.yaml, through the JSON document.

Reference values: DIGEST (ESPE 2011 thesis) "PD (ch. 3.2.2, annex A)", "PID (ch. 3.2.3, annex B)",
"PID in the z-plane (ch. 3.3)", "State feedback (ch. 3.4, annex D)". Each design is also checked
independently: closed-loop poles recomputed with python-control from the returned controller and
plant, and the angle/magnitude criteria at the target pole.
"""

from __future__ import annotations

import cmath
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from maglev_design.cli.design import compute_document

SPEC = Path(__file__).resolve().parent.parent / "specs" / "inteco_mls.yaml"


@pytest.fixture(scope="module")
def doc() -> dict:
    return compute_document(SPEC, (), ())


def _c(pairs) -> list[complex]:
    return sorted((complex(re, im) for re, im in pairs), key=lambda c: (round(c.real, 6), c.imag))


def _plant(doc):
    tf = doc["linear_model"]["transfer_function"]
    return np.array(tf["num"]), np.array(tf["den"])


def _closed_loop_poles(controller: dict, num_g, den_g, sign: str):
    """Poles of the loop closed with python-control's feedback (the second route)."""
    import control

    dt = controller.get("dt") or 0
    C = control.tf(controller["num"], controller["den"], dt)
    G = control.tf(list(num_g), list(den_g), dt)
    loop = control.feedback(C * G, 1, sign=+1 if sign == "positive" else -1)
    return sorted(control.poles(loop), key=lambda c: (round(c.real, 6), c.imag))


def test_pd_matches_the_thesis(doc):
    d = doc["designs"]["pd"]
    assert d["kind"] == "pd" and d["plane"] == "s" and d["feedback"] == "positive"
    t = d["target"]
    assert t["zeta"] == pytest.approx(0.0709, abs=5e-5)  # ESPE ch. 3.2.2
    assert t["wn"] == pytest.approx(92.75, abs=0.01)
    upper = max(_c(t["poles"]), key=lambda c: c.imag)
    assert upper.real == pytest.approx(-6.57, abs=0.005) and upper.imag == pytest.approx(
        92.52, abs=0.005
    )
    g = d["gains"]
    assert g["zeros"][0][0] == pytest.approx(-19.377, abs=5e-4)
    assert g["K_root_locus"] == pytest.approx(1.9668, abs=5e-5)
    assert g["K"] == pytest.approx(8.4872, abs=5e-5)  # after the 5 % error scaling (|Kpp| = 19)
    assert g["kd"] == pytest.approx(g["K"])
    assert g["kp"] == pytest.approx(164.46, abs=0.005)  # thesis text 164.34 (rounded factor)
    poles = _c(d["closed_loop"]["poles"])
    assert d["closed_loop"]["stable"] is True
    assert any(abs(p - complex(-5.99, 206.67)) < 0.01 for p in poles)
    assert any(abs(p - complex(-19.08, 0)) < 0.01 for p in poles)


def test_pd_sample_time_and_backward_euler(doc):
    d = doc["designs"]["pd"]
    assert d["sample_time"]["T"] == 1e-3  # annex A: T = 1/(25 wn/2pi) truncated to one digit
    assert d["sample_time"]["bound"] == pytest.approx(1.21e-3, abs=0.01e-3)
    (z,) = d["discrete"]
    assert z["method"] == "backward_euler" and z["dt"] == 1e-3
    # DIGEST: C(z) = (8651.6 z - 8487.2)/z (the thesis text prints +8480: a sign slip)
    assert z["num"] == pytest.approx([8651.6, -8487.2], abs=0.1)
    assert z["den"] == pytest.approx([1.0, 0.0])
    kp, kd, T = d["gains"]["kp"], d["gains"]["kd"], z["dt"]
    assert z["num"] == pytest.approx([kp + kd / T, -kd / T])  # Ec. 3.6 closed form


def test_pid_matches_the_thesis(doc):
    d = doc["designs"]["pid"]
    g = d["gains"]
    zeros = sorted(z[0] for z in g["zeros"])
    assert zeros == pytest.approx([-17.725, -10.117], abs=1e-3)  # ch. 3.2.3, 49 %/51 % split
    assert g["K"] == pytest.approx(3.4515, abs=5e-5)
    assert g["kp"] == pytest.approx(96.097, abs=5e-4)
    assert g["ki"] == pytest.approx(618.96, abs=0.01)
    assert g["kd"] == pytest.approx(3.4515, abs=5e-5)
    poles = _c(d["closed_loop"]["poles"])
    for ref in (complex(-1.53, 127.77), complex(-14.0, 1.57)):
        assert any(abs(p - ref) < 0.02 for p in poles), (ref, poles)
    be = next(z for z in d["discrete"] if z["method"] == "backward_euler")
    # DIGEST: C(z) = (3548.2 z^2 - 6999.0 z + 3451.5)/(z(z - 1))
    assert be["num"] == pytest.approx([3548.2, -6999.0, 3451.5], abs=0.1)
    assert be["den"] == pytest.approx([1.0, -1.0, 0.0])
    kp, ki, kd, T = g["kp"], g["ki"], g["kd"], be["dt"]
    # Ec. 2.35 closed form of the backward-Euler PID
    assert be["num"] == pytest.approx([kp + ki * T + kd / T, -kp - 2 * kd / T, kd / T])
    tu = next(z for z in d["discrete"] if z["method"] == "tustin")
    # Ec. 2.34 closed form of the Tustin PID: (kp + ki T/2 + 2kd/T) ... over (z^2 - 1)
    assert tu["num"] == pytest.approx(
        [kp + ki * T / 2 + 2 * kd / T, ki * T - 4 * kd / T, -kp + ki * T / 2 + 2 * kd / T]
    )
    assert tu["den"] == pytest.approx([1.0, 0.0, -1.0])


def test_pid_z_matches_the_thesis(doc):
    d = doc["designs"]["pid_z"]
    assert d["kind"] == "pid" and d["plane"] == "z"
    upper = max(_c(d["target"]["poles"]), key=lambda c: c.imag)
    assert upper.real == pytest.approx(0.9903, abs=5e-5) and upper.imag == pytest.approx(
        0.1272, abs=5e-5
    )
    zeros = sorted(z[0] for z in d["gains"]["zeros"])
    assert zeros == pytest.approx([0.9902, 0.9984], abs=5e-5)  # ch. 3.3
    assert d["gains"]["K"] == pytest.approx(3498.9, abs=0.05)
    assert d["controller"]["dt"] == 1e-3
    # ZOH plant at 1 ms: 8.6591e-7 (z+3.704)(z+0.2658)/((z-0.9694)(z-0.9625)(z-1.039)) for -G
    pz = d["plant_z"]
    zs = sorted(np.roots(pz["num"]).real)
    assert zs == pytest.approx([-3.704, -0.2658], abs=5e-4)
    assert abs(pz["num"][0]) == pytest.approx(8.6591e-7, rel=1e-4)


@pytest.mark.parametrize("name", ["pd", "pid", "pid_z"])
def test_closed_loop_poles_recomputed_with_control(doc, name):
    d = doc["designs"][name]
    num, den = _plant(doc)
    if d["plane"] == "z":
        num, den = np.array(d["plant_z"]["num"]), np.array(d["plant_z"]["den"])
    ours = _c(d["closed_loop"]["poles"])
    theirs = _closed_loop_poles(d["controller"], num, den, d["feedback"])
    assert len(ours) == len(theirs)
    for p, q in zip(ours, theirs, strict=True):
        assert abs(p - q) <= 1e-6 * max(1.0, abs(q))


@pytest.mark.parametrize("name", ["pd", "pid", "pid_z"])
def test_angle_and_magnitude_criteria_at_the_target(doc, name):
    d = doc["designs"][name]
    num, den = _plant(doc)
    if d["plane"] == "z":
        num, den = np.array(d["plant_z"]["num"]), np.array(d["plant_z"]["den"])
    target = max(_c(d["target"]["poles"]), key=lambda c: c.imag)
    K = d["gains"].get("K_root_locus", d["gains"]["K"])
    c = d["controller"]
    shape = np.polyval(c["num"], target) / np.polyval(c["den"], target) / d["gains"]["K"]
    loop = K * shape * np.polyval(num, target) / np.polyval(den, target)
    sign = 1 if d["feedback"] == "positive" else -1
    # characteristic equation 1 - sign*L = 0  =>  sign*L = 1 (angle 0 and magnitude 1)
    assert abs(sign * loop - 1) < 1e-6
    assert abs(cmath.phase(sign * loop)) < 1e-6


def test_state_feedback_gains_at_every_sample_time(doc):
    # ESPE ch. 3.4 / annex D
    ref = {
        1e-3: ([-1321.4, -10.0, 2.2], -1266.9),
        2e-3: ([-1220.2, -9.9, 2.3], -1162.9),
        5e-3: ([-929.02, -8.957, 2.55], -866.35),
    }
    sweep = doc["designs"]["state_feedback"]["per_sample_time"]
    assert [s["dt"] for s in sweep] == list(ref)
    for s in sweep:
        K, nbar = ref[s["dt"]]
        got = s["state_feedback"]
        for k, r in zip(got["K"], K, strict=True):
            digits = len(str(r).split(".")[1]) if "." in str(r) else 0
            assert k == pytest.approx(r, abs=1.01 * 10**-digits)
        assert got["Nbar"] == pytest.approx(nbar, abs=0.1)


def test_state_feedback_closed_loop_poles_are_the_mapped_targets(doc):
    import control

    d = doc["designs"]["state_feedback"]
    lm = doc["linear_model"]
    sysd = control.c2d(
        control.ss(lm["A"], lm["B"], lm["C"], lm["D"]), d["state_feedback"]["dt"], "zoh"
    )
    K = np.atleast_2d(d["state_feedback"]["K"])
    poles = np.linalg.eigvals(sysd.A - sysd.B @ K)
    zeta, wn, T = d["target"]["zeta"], d["target"]["wn"], d["state_feedback"]["dt"]
    s = [
        complex(-zeta * wn, wn * math.sqrt(1 - zeta**2)),
        complex(-zeta * wn, -wn * math.sqrt(1 - zeta**2)),
        -10 * zeta * wn,
    ]
    wanted = sorted(np.exp(np.array(s) * T), key=lambda c: (c.real, c.imag))
    assert sorted(poles, key=lambda c: (c.real, c.imag)) == pytest.approx(wanted, abs=1e-9)


def test_integral_action_has_zero_steady_state_error(doc):
    d = doc["designs"]["state_feedback_integral"]
    assert "Ki" in d["state_feedback"]
    assert d["closed_loop"]["stable"] is True
    assert d["closed_loop"]["step"]["steady_state"] == pytest.approx(1.0, abs=1e-9)


def test_observer_separation(doc):
    d = doc["designs"]["state_feedback_observer"]
    assert len(d["state_feedback"]["L"]) == 3
    assert len(d["closed_loop"]["poles"]) == 6  # controller (3) and observer (3) poles


def test_changing_a_target_gives_a_consistent_new_design():
    new = compute_document(SPEC, ("designs.pd.overshoot=70%",), ("pd",))["designs"]["pd"]
    zeta = abs(math.log(0.7)) / math.sqrt(math.pi**2 + math.log(0.7) ** 2)
    assert new["target"]["zeta"] == pytest.approx(zeta, rel=1e-9)
    assert new["target"]["wn"] == pytest.approx(4.6 / (zeta * 0.7), rel=1e-9)
    num, den = _plant({"linear_model": compute_document(SPEC, (), ())["linear_model"]})
    ours = _c(new["closed_loop"]["poles"])
    theirs = _closed_loop_poles(new["controller"], num, den, new["feedback"])
    assert ours == pytest.approx(theirs, abs=1e-6)


@pytest.mark.parametrize("kind", ["p", "pi"])
def test_p_and_pi_are_explained_with_exit_1(kind, tmp_path):
    env = {"MAGLEV_CACHE_DIR": str(tmp_path), "PATH": ""}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "maglev_design",
            "design",
            str(SPEC),
            "--json",
            "--set",
            f"designs.{kind}.kind={kind}",
            "--design",
            kind,
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 1, proc.stderr
    doc = json.loads(proc.stdout)
    reason = doc["designs"][kind]["error"]["reason"]
    assert "stabilises" in reason and "right half plane" in reason
    assert f"design '{kind}' cannot be met" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("name", "method"), [("pd", "backward_euler"), ("pid", "backward_euler"), ("pid", "tustin")]
)
def test_sampled_loop_of_the_discretised_controllers(doc, name, method):
    """The thesis' 1 ms discretisations, closed around the ZOH plant the MCU really sees.

    Second route: python-control c2d (zoh) of the plant and feedback with the discrete controller.
    Both agree that these lightly damped designs do not survive the hold's delay at 1 ms.
    """
    import control

    d = doc["designs"][name]
    z = next(z for z in d["discrete"] if z["method"] == method)
    num, den = _plant(doc)
    Gz = control.c2d(control.tf(list(num), list(den)), z["dt"], "zoh")
    Cz = control.tf(z["num"], z["den"], z["dt"])
    loop = control.feedback(Cz * Gz, 1, sign=+1 if d["feedback"] == "positive" else -1)
    worst = max(abs(p) for p in control.poles(loop))
    ours = max(abs(complex(*p)) for p in z["sampled_loop"]["poles"])
    assert ours == pytest.approx(worst, rel=1e-6)
    assert z["sampled_loop"]["stable"] is bool(worst < 1)
    assert worst > 1  # pd: |z| = 1.016; the warning says so
    assert any(method in w and "unstable" in w for w in doc["warnings"])
