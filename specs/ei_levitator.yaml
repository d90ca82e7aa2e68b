# E-I electromagnet teaching rig (1-30 kg, 2-5 mm gap).
# Source: UNMdP 2022 thesis: plant ch. 2 (eq. 2.31-2.32), current controller ch. 3 (eq. 3.53-3.55),
# gap estimator ch. 4 (eq. 4.45-4.47, table 4.1), inductance table 2.1.
name: ei_levitator
description: E-I electromagnet lifting a load of 1-30 kg across a 2-5 mm air gap
source: UNMdP 2022 thesis, ch. 2-4

parameters:
  N:    {value: 150,          unit: "1",   description: coil turns}
  A:    {value: 25 cm^2,      unit: m^2,   description: pole face area}
  mu0:  {value: 1.2566370614e-6, unit: H/m, description: vacuum permeability}
  M:    {value: 30 kg,        unit: kg,    description: levitated mass (rated load)}
  g:    {value: 9.8,          unit: m/s^2, description: gravity (eq. 2.31-2.32 use 9.8)}
  Y0:   {value: 4 mm,         unit: m,     description: operating air gap}
  R_L:  {value: 0.2 ohm,      unit: ohm,   description: coil resistance}
  L0:   {value: 16.44 mH,     unit: H,     description: "coil inductance at the operating gap (table 2.1, 4 mm)"}
  Kin:  {value: 0.32,         unit: "1",   description: input gain of the current controller (ch. 3)}
  H0:   {value: 53.33 mV/A,   unit: V/A,   description: Hall current sensor gain}
  tau:  {value: 25 ms,        unit: s,     description: differentiator time constant R1*C1 of the estimator}
  kslope: {value: 194690,     unit: A*s^-1/m, description: "slope of |di/dt| against the gap (table 4.1 fit, eq. 4.45)"}
  w_est: {value: 1000 rad/s,  unit: rad/s, description: estimator output filter pole}

derived:
  Kf: {value: N**2*mu0*A/4, unit: N*m^2/A^2, description: force constant K of F = K i^2/Yg^2}

model:
  states:
    Yg: {unit: m,   description: air gap, min: 0}
    v:  {unit: m/s, description: gap velocity (positive opening the gap)}
  inputs:
    i:  {unit: A, description: coil current, min: 0, max: 30}
  outputs:
    Yg: {unit: m, description: air gap}
  expressions:
    F: Kf*i**2/Yg**2              # magnetic force, F = i^2 N^2 mu0 A/(4 Yg^2)
  dynamics:
    Yg: v
    v: g - F/M

operating_point:
  fix: {Yg: Y0, v: 0}
  solve: [i]

blocks:
  current_controller:              # G_iL(s) = 6/(1 + s/12.17), eq. 3.55
    num: [Kin/H0]
    den: [L0/R_L, 1]
    input_unit: V
    output_unit: A
    description: hysteresis current controller, gain Kin/H0 and coil pole R_L/L0
  estimator:                       # H_estim(s) = 259.6/(1 + s/1000), eq. 4.47
    num: [tau*kslope*H0]
    den: [1/w_est, 1]
    input_unit: m
    output_unit: V
    description: gap estimator from the current slope, differentiator tau and 1 krad/s filter

cases:
  light: {M: 1 kg}
  rated: {M: 30 kg}

designs: {}
