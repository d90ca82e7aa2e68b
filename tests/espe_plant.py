"""The ESPE 2011 INTECO MLS plant, built by hand from the thesis formulas (not from the spec layer).

Parameters: thesis table 1.11; operating point x1 = 8 mm (ch. 1.3, DIGEST "Linearisation").
This is an independent route to the plant: the lead's model layer linearises with sympy.
"""

from __future__ import annotations

import math

import numpy as np

from maglev_design.lti import TransferFunction

# table 1.11
M = 0.0448  # kg
G_ACC = 9.78  # m/s^2
FEM_P1 = 0.120133  # H
FEM_P2 = 0.006705  # m
FI_P1 = 0.00121  # m·s
FI_P2 = 0.02835  # m
CI = -0.09276  # A
KI = 2.44643  # A
X1 = 0.008  # m, operating point

# equilibrium: x2' = 0 -> Fem = m g; x3' = 0 -> ki u + ci = x3
X3 = math.sqrt(M * G_ACC * FEM_P2 / FEM_P1 * math.exp(X1 / FEM_P2))
U0 = (X3 - CI) / KI
FI = (FI_P1 / FI_P2) * math.exp(-X1 / FI_P2)

# Jacobian of x2' = -Fem/m + g and x3' = (ki u + ci - x3)/fi(x1) at the equilibrium
A21 = X3**2 * FEM_P1 / (M * FEM_P2**2) * math.exp(-X1 / FEM_P2)  # d(x2')/dx1
A23 = -2 * X3 * FEM_P1 / (M * FEM_P2) * math.exp(-X1 / FEM_P2)  # d(x2')/dx3
A33 = -1 / FI
B3 = KI / FI

A = np.array([[0.0, 1.0, 0.0], [A21, 0.0, A23], [0.0, 0.0, A33]])
B = np.array([[0.0], [0.0], [B3]])
C = np.array([[1.0, 0.0, 0.0]])


def espe_plant() -> TransferFunction:
    """G(s) = a23·b3 / ((s² - a21)(s - a33)) ≈ -5235/(s³ + 31.07 s² - 1459 s - 45320)."""
    return TransferFunction((A23 * B3,), tuple(np.polymul([1.0, 0.0, -A21], [1.0, -A33])))
