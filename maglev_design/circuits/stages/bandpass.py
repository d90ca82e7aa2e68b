"""AC-coupled band-pass gain stage with a 2.5 V output bias (UNMdP fig. 6.6, ch. 6.4.1.2): a
difference amplifier with matched impedance pairs ``Z1 = R405 + 1/(s·C404)`` (= R409, C406) and
``Z2 = R404 ‖ C402`` (= R408 ‖ C407).

::

    Vin ──C404──R405──┬──(+) U1 ──┬── out
                      R408‖C407   │
                      2.5 V       │
    gnd ──C406──R409──┬──(-)      │
                      └─R404‖C402─┘

Derived (with matched pairs): ``s·C404·R404/((1 + s·C402·R404)(1 + s·C404·R405))``, output at
2.5 V.  Design: ``1/(2π·C404·R405) = f_low``, ``R404 = gain·R405``, ``1/(2π·C402·R404) = f_high``.
"""

from __future__ import annotations

import math

import numpy as np

from maglev_design.circuits.stages.base import VOP, Topology
from maglev_design.circuits.symbolic import Element


class BandPass(Topology):
    name = "bandpass_gain"
    figure = "UNMdP fig. 6.6"
    title = "AC-coupled band-pass gain stage"
    elements = (
        Element("V", "Vin", ("in", "0")),
        Element("V", "Vref", ("ref", "0")),
        Element("C", "C404", ("in", "a")),
        Element("R", "R405", ("a", "p")),
        Element("R", "R408", ("p", "ref")),
        Element("C", "C407", ("p", "ref")),
        Element("C", "C406", ("0", "b")),
        Element("R", "R409", ("b", "n")),
        Element("R", "R404", ("n", "out")),
        Element("C", "C402", ("n", "out")),
        Element("OA", "U1", ("p", "n", "out")),
    )
    parts = {
        "R405": "input resistor (sets the scale)",
        "C404": "coupling capacitor, f_low",
        "R404": "feedback resistor, gain R404/R405",
        "C402": "feedback capacitor, f_high",
        "R409": "matched to R405",
        "C406": "matched to C404",
        "R408": "matched to R404",
        "C407": "matched to C402",
    }
    tied = {"R409": "R405", "C406": "C404", "R408": "R404", "C407": "C402"}
    sources = {"Vin": 0.0, "Vref": VOP}
    signal = "Vin"
    fixed_default = {"R405": 1e3}
    target_default = {"bias": VOP}
    targets_help = {"gain": "pass-band gain", "f_low": "Hz", "f_high": "Hz", "bias": "V"}

    def design(self, targets, fixed, options):
        r405 = fixed["R405"]
        r404 = targets["gain"] * r405
        c404 = 1 / (2 * math.pi * targets["f_low"] * r405)
        c402 = 1 / (2 * math.pi * targets["f_high"] * r404)
        return {
            "R405": r405,
            "C404": c404,
            "R404": r404,
            "C402": c402,
            "R409": r405,
            "C406": c404,
            "R408": r404,
            "C407": c402,
        }

    def figures_units(self, options):
        return {"gain": "", "f_low": "Hz", "f_high": "Hz", "bias": "V"}

    def figures(self, values, options):
        r = self.response(values)
        poles = sorted(-np.real(r.poles))
        k = r.num[0] if len(r.num) == 2 else float("nan")
        return {
            "gain": float(k / poles[-1]),
            "f_low": poles[0] / (2 * math.pi),
            "f_high": poles[-1] / (2 * math.pi),
            "bias": r.dc,
        }

    def target_tf(self, targets, options):
        wl, wh = 2 * math.pi * targets["f_low"], 2 * math.pi * targets["f_high"]
        return [targets["gain"] * wh, 0.0], [1.0, wl + wh, wl * wh]

    def band(self, targets, options):
        return 2 * math.pi * targets["f_low"] / 10, 2 * math.pi * targets["f_high"] * 2


TOPOLOGY = BandPass()
