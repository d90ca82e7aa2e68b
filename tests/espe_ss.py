"""The ESPE 2011 INTECO MLS plant (thesis 001_88cba8ce91ee0685), linearised by hand at x1 = 8 mm.

Built from the thesis' own formulas (Ec. 1.1-1.5, annex D MATLAB code) and table 1.11, so the
state-feedback tests do not depend on the model layer.  States: x1 position [m], x2 velocity
[m/s], x3 coil current [A]; input u (dimensionless control, 0..1); output x1.

Checked values (DIGEST.md, "Linearisation at x1 = 8 mm (checked)"): x3 = 0.2840 A, u = 0.1540,
a21 = 1458.6, a23 = -68.8819, a33 = -31.0685, b3 = 76.0068.
"""

from __future__ import annotations

import math

from maglev_design.lti import StateSpace

# Table 1.11 (ESPE thesis)
m = 0.0448  # kg
g = 9.78  # m/s^2
FemP1 = 0.120133  # H
FemP2 = 0.006705  # m
fiP1 = 0.00121  # m s
fiP2 = 0.02835  # m
ci = -0.09276  # A
ki = 2.44643  # A
x1 = 0.008  # m, operating point

fi = (fiP1 / fiP2) * math.exp(-x1 / fiP2)  # s
x3 = math.sqrt(m * g * FemP2 / FemP1 * math.exp(x1 / FemP2))  # A, equilibrium current
u0 = (x3 - ci) / ki  # equilibrium control

a21 = x3**2 * FemP1 / (m * FemP2**2) * math.exp(-x1 / FemP2)
a23 = -2 * x3 * FemP1 / (m * FemP2) * math.exp(-x1 / FemP2)
a33 = -1 / fi
b3 = ki / fi

A = ((0.0, 1.0, 0.0), (a21, 0.0, a23), (0.0, 0.0, a33))
B = ((0.0,), (0.0,), (b3,))
C = ((1.0, 0.0, 0.0),)
D = ((0.0,),)

STATE_NAMES = ("x1 position", "x2 velocity", "x3 current")
STATE_UNITS = ("m", "m/s", "A")


def plant(*, b3_scale: float = 1.0, a21_scale: float = 1.0) -> StateSpace:
    """The linear ESPE plant; the scales perturb it for robustness tests (1.0 = nominal)."""
    A_ = ((0.0, 1.0, 0.0), (a21 * a21_scale, 0.0, a23), (0.0, 0.0, a33))
    B_ = ((0.0,), (0.0,), (b3 * b3_scale,))
    return StateSpace(A_, B_, C, D)


# Design targets of ch. 3.4.1 / annex D: MP 80 %, Ts 0.3 s
MP = 0.80
TS = 0.3
ZETA = abs(math.log(MP)) / math.sqrt(math.pi**2 + math.log(MP) ** 2)
WN = 4.6 / (ZETA * TS)
DOMINANT = (
    complex(-ZETA * WN, WN * math.sqrt(1 - ZETA**2)),
    complex(-ZETA * WN, -WN * math.sqrt(1 - ZETA**2)),
)
