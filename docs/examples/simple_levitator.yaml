# A simple 1-DOF levitator: a steel disc held under an electromagnet, the coil driven by a
# linear voltage amplifier (u = command voltage, 0-10 V) and the gap read by an optical sensor.
# Every value below is made up for the example; see docs/spec.md for each key.
name: simple_levitator
description: steel disc under an electromagnet, linear voltage amplifier, optical gap sensor
source: docs/spec.md (example)

parameters:                    # number (SI), "value unit", or {value, unit, description}
  m:   {value: 100 g,   unit: kg,    description: levitated mass}
  g:   {value: 9.81,    unit: m/s^2, description: gravity}
  N:   {value: 500,     unit: "1",   description: coil turns}
  Ap:  {value: 4 cm^2,  unit: m^2,   description: pole face area}
  mu0: {value: 1.2566370614e-6, unit: H/m, description: vacuum permeability}
  R:   {value: 4 ohm,   unit: ohm,   description: coil resistance}
  L:   {value: 50 mH,   unit: H,     description: coil inductance (taken constant)}
  Ka:  {value: 2,       unit: "1",   description: amplifier voltage gain (V/V)}
  x0:  {value: 5 mm,    unit: m,     description: operating air gap}
  Ks:  {value: 1 V/mm,  unit: V/m,   description: gap sensor gain}
  ws:  {value: 2 kHz,   unit: rad/s, description: sensor bandwidth (2 kHz is converted to rad/s)}

derived:                       # evaluated in order, from parameters and earlier derived names
  k: {value: mu0*N**2*Ap/4, unit: N*m^2/A^2, description: force constant of F = k (i/x)^2}

model:
  states:
    x: {unit: m,   description: air gap (positive downwards), min: 0, max: 20e-3}
    v: {unit: m/s, description: velocity of the disc (positive downwards)}
    i: {unit: A,   description: coil current, min: 0}        # picks the positive root
  inputs:
    u: {unit: V,   description: amplifier command, min: 0, max: 10}
  outputs:
    x: {unit: m,   description: measured gap}                  # named like a state: y = x
  expressions:
    F: k*(i/x)**2                                              # magnetic force
  dynamics:
    x: v
    v: g - F/m
    i: (Ka*u - R*i)/L

operating_point:
  fix: {x: x0, v: 0}           # hold the disc at the operating gap, at rest
  solve: [i, u]                # equilibrium current and command

blocks:
  sensor:                      # Ks / (1 + s/ws)
    num: [Ks]
    den: [1/ws, 1]
    input_unit: m
    output_unit: V
    description: optical gap sensor with its first-order bandwidth

cases:                         # the designs' closed loops are re-checked at each case
  light: {m: 50 g}
  heavy: {m: 200 g}

designs:
  pid:
    kind: pid
    overshoot: 20 %
    settling_time: 0.3 s
    sample_time: {rule: wn_multiple, factor: 25}
    discrete: [tustin, backward_euler]
  state_feedback:
    kind: state_feedback
    plane: z
    overshoot: 5 %
    settling_time: 0.2 s
    sample_time: 1 ms
    extra_poles: {multiple: 10}
    integral: true
