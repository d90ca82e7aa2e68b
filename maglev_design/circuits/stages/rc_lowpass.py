"""First-order RC low-pass with a follower (UNMdP fig. 6.7, the DC component of the coil current
for the ADC; 10 kΩ / 160 nF for 100 Hz).

::

    Vin ──R401──┬──(+) U1 ──┬── out
                C401        │ (-) tied to out
                gnd

Derived: ``1/(1 + s·R401·C401)``.
"""

from __future__ import annotations

import math

from maglev_design.circuits.stages.base import Topology, dc_gain, first_order_figures
from maglev_design.circuits.symbolic import Element


class RCLowpass(Topology):
    name = "rc_lowpass"
    figure = "UNMdP fig. 6.7"
    title = "first-order RC low-pass with follower"
    elements = (
        Element("V", "Vin", ("in", "0")),
        Element("R", "R401", ("in", "p")),
        Element("C", "C401", ("p", "0")),
        Element("OA", "U1", ("p", "out", "out")),
    )
    parts = {"R401": "series resistor", "C401": "capacitor, 1/(2π·R401·C401) = f_c"}
    sources = {"Vin": 0.0}
    signal = "Vin"
    fixed_default = {"R401": 10e3}
    targets_help = {"f_c": "Hz"}

    def design(self, targets, fixed, options):
        if "C401" in fixed:
            return {
                "C401": fixed["C401"],
                "R401": 1 / (2 * math.pi * targets["f_c"] * fixed["C401"]),
            }
        return {"R401": fixed["R401"], "C401": 1 / (2 * math.pi * targets["f_c"] * fixed["R401"])}

    def figures_units(self, options):
        return {"f_c": "Hz", "gain": ""}

    def target_figures(self, targets, options):
        return {"f_c": targets["f_c"], "gain": 1.0}

    def figures(self, values, options):
        r = self.response(values)
        return {"f_c": first_order_figures(r)["pole"] / (2 * math.pi), "gain": dc_gain(r)}

    def target_tf(self, targets, options):
        w = 2 * math.pi * targets["f_c"]
        return [w], [1.0, w]

    def band(self, targets, options):
        w = 2 * math.pi * targets["f_c"]
        return w / 100, w * 10


TOPOLOGY = RCLowpass()
