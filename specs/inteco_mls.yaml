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
