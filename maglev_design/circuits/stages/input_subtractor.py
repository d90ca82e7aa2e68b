"""Current-controller input stage and subtractor ``Ve = Kin·V_ILref - V_ILfeed + Vop`` (UNMdP
fig. 3.18, eq. 3.34-3.39): :mod:`.summing_difference` with R1 (from V_ILref), R2 (from Vop),
R3 (shunt), R5 (from V_ILfeed) and R4 (feedback); R1 = R4 = R5 = 10 kΩ fixed.
"""

from __future__ import annotations

from maglev_design.circuits.stages.base import VOP
from maglev_design.circuits.stages.summing_difference import SummingDifference

TOPOLOGY = SummingDifference(
    "input_subtractor",
    "UNMdP fig. 3.18",
    "input gain Kin and subtractor",
    {"Rp1": "R1", "Rp2": "R2", "Rs": "R3", "Rm": "R5", "Rf": "R4"},
    {"P1": "ViLref", "P2": "Vop", "M": "ViLfeed"},
    fixed_default={"R1": 10e3, "R5": 10e3},
    target_default={"gain_p2": 1.0, "gain_m": 1.0},
    dc={"ViLref": 0.0, "Vop": VOP, "ViLfeed": 0.0},
    help_={
        "gain_p1": "Kin (gain from V_ILref)",
        "gain_p2": "gain from Vop (1)",
        "gain_m": "gain from V_ILfeed (1)",
    },
)
