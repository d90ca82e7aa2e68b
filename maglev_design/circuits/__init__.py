"""Analog realisation: op-amp stages, standard component values, power-stage sizing, SPICE.

Layout: :mod:`.series` (IEC 60063 E-series and rounding), :mod:`.symbolic` (node equations
solved with sympy), :mod:`.stages` (one module per topology), :mod:`.realize` (stages from the
spec and the design results), :mod:`.sizing` (the current-controller and estimator rules of the
UNMdP thesis) and :mod:`.spice` (netlists; the ngspice runner is the separate adapter
:mod:`.ngspice`).  Everything is pure except :mod:`.ngspice`.
"""
