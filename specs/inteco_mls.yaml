# INTECO Magnetic Levitation System: a steel ball held under a coil.
# Source: ESPE 2011 thesis (the project's reference rig), model Ec. 1.1-1.5, parameters of
# table 1.11 with the names of the annex MATLAB code, designs of ch. 3.
name: inteco_mls
description: INTECO MLS steel ball under an electromagnet, position x1 measured from the coil
source: ESPE 2011 thesis, ch. 1 (Ec. 1.1-1.5, table 1.11) and ch. 3 / annexes A-D

parameters:
  m:     {value: 0.0448 kg,    unit: kg,     description: ball mass}
  g:     {value: 9.78,         unit: m/s^2,  description: gravity (thesis value)}
  Femp1: {value: 0.120133 H,   unit: H,      description: force constant FemP1}
  Femp2: {value: 6.705e-3 m,   unit: m,      description: force decay length FemP2}
  fip1:  {value: 1.21e-3,      unit: m*s,    description: coil time-constant law fiP1}
  fip2:  {value: 2.835e-2 m,   unit: m,      description: coil time-constant law fiP2}
  ci:    {value: -0.09276 A,   unit: A,      description: actuator offset}
  ki:    {value: 2.44643 A,    unit: A,      description: actuator gain (A per unit of u)}
  x3MIN: {value: -0.03460 A,   unit: A,      description: minimum coil current}
  uMIN:  {value: 0.04697,      unit: "1",    description: minimum control signal}
  x10:   {value: 8 mm,         unit: m,      description: operating position of the ball}

model:
  states:
    x1: {unit: m,   description: ball position (distance from the coil), min: 0, max: 0.016}
    x2: {unit: m/s, description: ball velocity}
    x3: {unit: A,   description: coil current, min: x3MIN}
  inputs:
    u:  {unit: "1", description: control signal (PWM duty), min: uMIN, max: 1}
  outputs:
    x1: {unit: m, description: measured ball position}
  expressions:
    Fem: x3**2*(Femp1/Femp2)*exp(-x1/Femp2)     # electromagnetic force, Ec. 1.4
    fi: (fip1/fip2)*exp(-x1/fip2)              # coil time constant, Ec. 1.5
  dynamics:                                   # Ec. 1.1-1.3
    x1: x2
    x2: -Fem/m + g
    x3: (ki*u + ci - x3)/fi

operating_point:
  fix: {x1: x10, x2: 0}
  solve: [x3, u]

# Designs of ch. 3 (targets of ch. 3.2-3.4, annexes A-D). P and PI cannot stabilise this plant:
#   maglev design specs/inteco_mls.yaml --set designs.p.kind=p     explains why (exit 1).
designs:
  pd:                                  # ch. 3.2.2, annex A
    kind: pd
    overshoot: 80 %
    settling_time: 0.7 s
    steady_state_error: 5 %            # rescales K so |Kpp| = 19
    sample_time: {rule: wn_multiple, factor: 25}   # ws >= 25 wn -> T = 1 ms
    discrete: [backward_euler]         # Ec. 3.6
  pid:                                 # ch. 3.2.3, annex B
    kind: pid
    overshoot: 96.3 %
    settling_time: 3 s
    zero_split: 49 %
    sample_time: {rule: wn_multiple, factor: 25}
    discrete: [backward_euler, tustin] # Ec. 2.35 and 2.34
  pid_z:                               # ch. 3.3, annex C
    kind: pid
    plane: z
    overshoot: 96.3 %
    settling_time: 3 s
    zero_split: 49 %
    sample_time: {rule: wn_multiple, factor: 25}
  state_feedback:                      # ch. 3.4, annex D
    kind: state_feedback
    plane: z
    overshoot: 80 %
    settling_time: 0.3 s
    extra_poles: {multiple: 10}        # third pole at -10 zeta wn
    method: ackermann
    sample_times: [1 ms, 2 ms, 5 ms]
  state_feedback_integral:             # beyond the thesis: ch. 4 ends with ~21 % error and
    kind: state_feedback               # recommends integral action
    plane: z
    overshoot: 80 %
    settling_time: 0.3 s
    extra_poles: {multiple: 10}
    integral: true                     # integrator pole by the same -10 zeta wn rule
    sample_time: 1 ms
  state_feedback_observer:             # full-order observer for the unmeasured x2, x3
    kind: state_feedback
    plane: z
    overshoot: 80 %
    settling_time: 0.3 s
    extra_poles: {multiple: 10}
    observer: {multiple: 5, form: predictor}
    sample_time: 1 ms

# Lab measurements of ch. 1.2.2 (maglev identify; docs/identification.md). The typed parameters
# above (table 1.11) stay in use: no fit has `use:`, so every design number is unchanged.
# Add `use: thesis` or `use: least_squares` to a fit to design with its values instead.
measurements:
  tables:
    sensor:              # ESPE 2011, table 1.2: photoelectric sensor, voltage vs distance
      source: ESPE 2011, table 1.2
      columns:
        x1: {unit: m, values: [0.0000, 0.0007, 0.0014, 0.0021, 0.0028, 0.0035, 0.0042, 0.0049, 0.0056,
                               0.0063, 0.0070, 0.0077, 0.0084, 0.0091, 0.0098, 0.0105, 0.0112, 0.0119,
                               0.0126, 0.0133, 0.0140, 0.0147, 0.0154, 0.0161, 0.0168, 0.0175, 0.0182]}
        V:  {unit: V, values: [9.0278, 9.0132, 8.9936, 9.0034, 8.9741, 8.8911, 8.7298, 8.4954, 8.1485,
                               7.6991, 7.1666, 6.5901, 5.9990, 5.4128, 4.8803, 4.3967, 3.9033, 3.4978,
                               3.1314, 2.8188, 2.5403, 2.3302, 2.1593, 2.0420, 1.9638, 1.9101, 1.8906]}
    static_actuator:     # ESPE 2011, table 1.3: static actuator constants for ramp gains 0.1-1.0
      source: ESPE 2011, table 1.3
      columns:
        gain:  {unit: "1", values: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]}
        uMIN:  {unit: "1", values: [0.04094, 0.04188, 0.04182, 0.04376, 0.04470, 0.04764, 0.04858, 0.04752, 0.05346, 0.05940]}
        x3MIN: {unit: A, values: [-0.04025, -0.03918, -0.03927, -0.03771, -0.03697, -0.03388, -0.03323, -0.03517, -0.02876, -0.02156]}
        ki:    {unit: A, values: [2.55640, 2.60069, 2.60918, 2.59731, 2.57991, 2.55937, 2.53586, 2.50775, 2.47713, 2.44185]}
        ci:    {unit: A, values: [-0.10164, -0.10518, -0.10607, -0.10467, -0.10174, -0.09770, -0.09204, -0.08401, -0.07376, -0.06084]}
    minimum_control:     # ESPE 2011, table 1.5: current x3 that lifts the ball from position x1
      source: ESPE 2011, table 1.5
      columns:
        x1: {unit: m, values: [0.00413, 0.00563, 0.00700, 0.00835, 0.00974, 0.01112, 0.01252]}
        x3: {unit: A, values: [0.20978, 0.23978, 0.26250, 0.31118, 0.33368, 0.36893, 0.41228]}
    force_pairs:         # ESPE 2011, the six FemP1/FemP2 pairs printed above table 1.6
      source: ESPE 2011, ch. 1.2.2, pairs above table 1.6
      columns:
        FemP1: {unit: H, values: [0.1170168, 0.1216147, 0.1469374, 0.1044882, 0.1116414, 0.1190979]}
        FemP2: {unit: m, values: [0.0056020, 0.0075345, 0.0039899, 0.0099080, 0.0069061, 0.0062873]}
    dynamic_actuator:    # ESPE 2011, table 1.7: pulse tests with the ball at x1
      source: ESPE 2011, table 1.7
      columns:
        x1: {unit: m, values: [0.00425, 0.00565, 0.00705, 0.00845, 0.00985, 0.01125, 0.01315]}
        ki: {unit: A, values: [2.37638, 2.35717, 2.36273, 2.35534, 2.31507, 2.32419, 2.33345]}
        fi: {unit: s, values: [0.03282, 0.03219, 0.03140, 0.03086, 0.02397, 0.02821, 0.02973]}
    time_constant_pairs: # ESPE 2011, table 1.9 as printed (row 1 fiP2 is 0.07223 from table 1.7)
      source: ESPE 2011, table 1.9
      columns:
        fiP1: {unit: m*s, values: [0.00253, 0.00201, 0.00275, 0.00079, -0.00007, -0.00075]}
        fiP2: {unit: m, values: [0.02774, 0.05640, 0.08022, 0.00555, -0.00861, -0.03620]}
  fits:
    sensor_curve:        # the thesis shows figure 1.1 only; a cubic for reference
      table: sensor
      model: polynomial
      x: x1
      y: V
      degree: 3
    static_actuator:     # table 1.4: averages of table 1.3
      table: static_actuator
      model: mean
      columns: [uMIN, x3MIN, ki, ci]
      yields: {uMIN: uMIN, x3MIN: x3MIN, ci: ci}
      expect: {uMIN: 0.04697, x3MIN: -0.03460, ki: 2.54655, ci: -0.09276}
    force:               # Ec. 1.6-1.8 on table 1.5 -> table 1.6; F = m*g lifts the ball
      table: minimum_control
      model: force_law
      x: x1
      y: x3
      force: m*g
      yields: {P1: Femp1, P2: Femp2}
      expect: {P1: 0.1201327, P2: 0.0067046}
    force_printed_pairs: # table 1.6 = the mean of the printed pairs
      table: force_pairs
      model: mean
      columns: [FemP1, FemP2]
      expect: {FemP1: 0.1201327, FemP2: 0.0067046}
    dynamic_actuator:    # table 1.8: averages of table 1.7
      table: dynamic_actuator
      model: mean
      columns: [ki, fi]
      expect: {ki: 2.3463, fi: 0.0299}
    ki:                  # ch. 1.2.2: ki = mean of tables 1.4 and 1.8 -> table 1.11
      model: mean_of
      of: [static_actuator.ki, dynamic_actuator.ki]
      yields: {value: ki}
      expect: {value: 2.44643}
    time_constant:       # Ec. 1.9-1.11 on table 1.7 -> table 1.10
      table: dynamic_actuator
      model: time_constant
      x: x1
      y: fi
      yields: {P1: fip1, P2: fip2}
      expect: {P1: 0.00121, P2: 0.02835}
    time_constant_printed_pairs:  # the mean of table 1.9 as printed is not table 1.10
      table: time_constant_pairs
      model: mean
      columns: [fiP1, fiP2]
      expect: {fiP1: 0.00121, fiP2: 0.02835}
