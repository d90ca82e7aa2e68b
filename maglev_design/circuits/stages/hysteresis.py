"""Hysteresis comparator of the current controller (UNMdP fig. 3.22, eq. 3.46-3.50).

::

    Ve ───────────(-) U1 ──┬── Vh (0 / 5 V)
    2.5 V ──R8──┬─(+)      │
                └────R7────┘

Derived (node equation at (+)): ``V+ = Vh·R8/(R7 + R8) + 2.5 V·R7/(R7 + R8)``; the thresholds are
V+ at Vh = 0 and Vh = 5 V, the width ``5 V·R8/(R7 + R8) = ΔI·H0``.  The comparator is nonlinear:
its SPICE check is a transient with a behavioural comparator.
"""

from __future__ import annotations

from maglev_design.circuits.stages.base import VOP, Topology
from maglev_design.circuits.symbolic import Element


class Hysteresis(Topology):
    name = "hysteresis_comparator"
    figure = "UNMdP fig. 3.22"
    title = "hysteresis comparator"
    elements = (
        Element("V", "Vref", ("ref", "0")),
        Element("V", "Vh", ("out", "0")),
        Element("R", "R7", ("out", "p")),
        Element("R", "R8", ("ref", "p")),
    )
    parts = {"R7": "positive feedback from the output", "R8": "divider from 2.5 V"}
    sources = {"Vref": VOP, "Vh": 0.0}
    signal = None
    output = "p"
    fixed_default = {"R7": 200e3}
    targets_help = {"width": "V (ΔI·H0); options v_low/v_high: the output levels (0 V / 5 V)"}

    def levels(self, options):
        return options.get("v_low", 0.0), options.get("v_high", 5.0)

    def design(self, targets, fixed, options):
        r7 = fixed["R7"]
        lo, hi = self.levels(options)
        swing = hi - lo
        w = targets["width"]
        return {"R7": r7, "R8": r7 * w / (swing - w)}

    def figures_units(self, options):
        return {"width": "V", "threshold_low": "V", "threshold_high": "V"}

    def target_figures(self, targets, options):
        return {"width": targets["width"]}

    def thresholds(self, values, v_low=0.0, v_high=5.0) -> tuple[float, float]:
        return (self.node_dc(values, "p", {"Vh": v_low}), self.node_dc(values, "p", {"Vh": v_high}))

    def figures(self, values, options):
        lo, hi = self.thresholds(values, *self.levels(options))
        return {"width": hi - lo, "threshold_low": lo, "threshold_high": hi}

    def response(self, values, sources=None):
        raise TypeError("a comparator has no transfer function")


TOPOLOGY = Hysteresis()
