"""R_L-compensation bias generator ``Vbias = 2.5 V - H0·I_L·τ·R_L/L`` (UNMdP fig. 4.22,
eq. 4.39-4.42): the circuit of :mod:`.biased_lowpass` with C1 ‖ R4 (feedback), R3 (input from
V_IL_feed = H0·I_L + 0.1 V) and R2/R1 (divider from Vop).

Design: ``R4/R3 = τ·R_L/L`` (0.304), ``1/(2π·C1·R4) = 100 Hz``, and the divider so that the output is
2.5 V at I_L = 0 (V_IL_feed = 0.1 V).  (The thesis prints C1 = 5.14 µF: 1/(2π·100 Hz·304 Ω) is
5.24 µF; and R2 = 291.8 Ω, while condition 2 gives 288.3 Ω.)
"""

from __future__ import annotations

from maglev_design.circuits.stages.biased_lowpass import BiasedLowpass

TOPOLOGY = BiasedLowpass(
    "rl_compensation",
    "UNMdP fig. 4.22",
    "R_L-compensation bias generator",
    {"Rin": "R3", "Rf": "R4", "Cf": "C1", "Rtop": "R2", "Rbot": "R1"},
    input_dc=0.1,
    fixed_default={"R3": 1e3, "R1": 1e3},
    roles={
        "Cf": "averaging capacitor, 1/(2π·C1·R4) = f_c",
        "Rf": "feedback, R4/R3 = τ·R_L/L",
        "Rin": "input resistor from V_IL_feed",
        "Rtop": "divider from Vop (top)",
        "Rbot": "divider (bottom)",
    },
)
