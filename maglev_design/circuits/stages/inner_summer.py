"""Inner-loop summer ``Ve_int = 2.5 V + V_estim - V_refc`` (UNMdP fig. 5.27, eq. 5.35-5.38):
:mod:`.summing_difference` without shunt, R302 (from 2.5 V), R304 (from V_estim), R306 (from
V_refc), R308 (feedback), all 1 kΩ.
"""

from __future__ import annotations

from maglev_design.circuits.stages.summing_difference import SummingDifference

TOPOLOGY = SummingDifference(
    "inner_summer",
    "UNMdP fig. 5.27",
    "inner-loop summer with 2.5 V bias",
    {"Rp1": "R302", "Rp2": "R304", "Rs": "R3xx", "Rm": "R306", "Rf": "R308"},
    {"P1": "Vop", "P2": "Vestim", "M": "Vrefc"},
    fixed_default={"R302": 1e3, "R306": 1e3},
    target_default={"gain_p1": 1.0, "gain_p2": 1.0, "gain_m": 1.0},
    shunt=False,
)
