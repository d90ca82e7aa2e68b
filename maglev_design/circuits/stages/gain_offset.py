"""Gain stage with offset removal ``V_ILref = 2.5 V + K·(Vaf_out - 2.5 V)`` (UNMdP fig. 5.31,
eq. 5.52-5.56): :mod:`.summing_difference` without shunt; R319 (from 2.5 V) and R321 (from the
lead output) at (+), R322 (from 2.5 V) and R323 (feedback) at (-).  Targets: ``K``; R321 and R322
fixed (1 kΩ).  The transfer function is taken from the signal input Vaf (gain +K).
"""

from __future__ import annotations

from maglev_design.circuits.stages.base import VOP
from maglev_design.circuits.stages.summing_difference import SummingDifference


class GainOffset(SummingDifference):
    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.signal = self.inputs["P2"]
        self.targets_help = {"K": "AC gain of the stage"}

    def specialise(self, targets, fixed, options):
        return self

    def with_parts(self, refs):
        return self

    def _expand(self, targets):
        k = targets["K"]
        return {"gain_p1": 1.0, "gain_p2": k, "gain_m": k}

    def design(self, targets, fixed, options):
        return super().design(self._expand(targets), fixed, options)

    def figures_units(self, options):
        return {"K": "", "offset_gain": ""}

    def target_figures(self, targets, options):
        return {"K": targets["K"], "offset_gain": 1.0}

    def figures(self, values, options):
        f = super().figures(values, options)
        # the 2.5 V reaches the output through P1 and M: their net gain must be 1 - K + K = 1,
        # i.e. the offset of the input is removed and the output sits at 2.5 V
        return {"K": f["gain_p2"], "offset_gain": f["gain_p1"] - f["gain_m"] + f["gain_p2"]}

    def target_tf(self, targets, options):
        return [targets["K"]], [1.0]


TOPOLOGY = GainOffset(
    "gain_offset",
    "UNMdP fig. 5.31",
    "gain stage with offset removal",
    {"Rp1": "R319", "Rp2": "R321", "Rs": "R3xx", "Rm": "R322", "Rf": "R323"},
    {"P1": "Vop", "P2": "Vaf", "M": "Vop2"},
    fixed_default={"R321": 1e3, "R322": 1e3},
    target_default={},
    shunt=False,
    dc={"Vop": VOP, "Vaf": VOP, "Vop2": VOP},
)
