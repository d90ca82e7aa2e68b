"""Non-inverting gain with a first-order roll-off of its excess gain (UNMdP fig. 6.8: the DAC
output of the compensator, DC gain 5/3.3 and a 1.75 kHz pole).

::

    Vin ─────────(+) U1 ──┬── out
            ┌────(-)      │
           R400  └─R402‖C400─┘
           gnd

Derived: ``1 + (R402/R400)/(1 + s·C400·R402)``: DC gain ``1 + R402/R400``, pole
``1/(C400·R402)``, unity gain at high frequency.
"""

from __future__ import annotations

import math

import numpy as np

from maglev_design.circuits.stages.base import Topology, dc_gain
from maglev_design.circuits.symbolic import Element


class ShelfLowpass(Topology):
    name = "shelf_lowpass"
    figure = "UNMdP fig. 6.8"
    title = "non-inverting gain with first-order low-pass"
    elements = (
        Element("V", "Vin", ("in", "0")),
        Element("R", "R400", ("n", "0")),
        Element("R", "R402", ("n", "out")),
        Element("C", "C400", ("n", "out")),
        Element("OA", "U1", ("in", "n", "out")),
    )
    parts = {
        "R400": "gain resistor to ground",
        "R402": "feedback, DC gain 1 + R402/R400",
        "C400": "feedback capacitor, 1/(2π·C400·R402) = f_c",
    }
    sources = {"Vin": 0.0}
    signal = "Vin"
    fixed_default = {"R400": 10e3}
    targets_help = {"gain": "DC gain (> 1)", "f_c": "Hz (pole of the excess gain)"}

    def design(self, targets, fixed, options):
        r400 = fixed["R400"]
        r402 = (targets["gain"] - 1) * r400
        return {"R400": r400, "R402": r402, "C400": 1 / (2 * math.pi * targets["f_c"] * r402)}

    def figures_units(self, options):
        return {"gain": "", "f_c": "Hz"}

    def figures(self, values, options):
        r = self.response(values)
        return {"gain": dc_gain(r), "f_c": float(-np.real(r.poles[0])) / (2 * math.pi)}

    def target_tf(self, targets, options):
        w, g = 2 * math.pi * targets["f_c"], targets["gain"]
        return [1.0, g * w], [1.0, w]

    def band(self, targets, options):
        w = 2 * math.pi * targets["f_c"]
        return w / 100, w * 10


TOPOLOGY = ShelfLowpass()
