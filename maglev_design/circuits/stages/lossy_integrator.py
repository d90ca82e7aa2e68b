"""Outer compensator: lossy integrator ``-Kint/(1 + s/p)`` with a 2.5 V bias (UNMdP fig. 5.26,
eq. 5.26-5.34).  The circuit is :mod:`.biased_lowpass` with the thesis' designators
C300 ‖ R300 (feedback), R305 (input), R307/R311 (bias divider).

The thesis sizes the divider for an input without operating point (eq. 5.32, ``input_dc: 0``):
``R307 = Kint·R311``.  If the input sits at 2.5 V, set ``input_dc: 2.5 V`` and the (+) input must be
2.5 V itself.
"""

from __future__ import annotations

from maglev_design.circuits.stages.biased_lowpass import BiasedLowpass

TOPOLOGY = BiasedLowpass(
    "lossy_integrator",
    "UNMdP fig. 5.26",
    "lossy integrator with bias",
    {"Rin": "R305", "Rf": "R300", "Cf": "C300", "Rtop": "R307", "Rbot": "R311"},
    input_dc=0.0,
    fixed_default={"C300": 22e-6},
    roles={
        "Cf": "integrator capacitor",
        "Rf": "pole resistor, R300·C300 = 1/p",
        "Rin": "input resistor, R300/R305 = Kint",
        "Rtop": "bias divider (top, from 2.5 V)",
        "Rbot": "bias divider (bottom)",
    },
)
