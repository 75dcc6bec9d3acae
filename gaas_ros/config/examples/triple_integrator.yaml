# Gallery 1: a triple integrator (jerk-driven axis) refined from a single integrator, with the
# certificate written by `gaas synthesize triple_integrator_synthesis.yaml -o triple_integrator.yaml`
# (max_rate, drift_fraction 0.6); a gain-scheduled û = −k̂(x̂) x̂ whose two jumps the certificate admits.
name: triple_integrator
description: Jerk-driven axis (position, velocity, acceleration; y = position) refined
  from a single integrator x̂' = û; û = −k̂(x̂) x̂ with a gain schedule that jumps
  at x̂ = 2.5 and x̂ = 1.
concrete:
  A:
  - - 0
    - 1
    - 0
  - - 0
    - 0
    - 1
  - - 0
    - 0
    - 0
  B:
  - - 0
  - - 0
  - - 1
  C:
  - - 1
    - 0
    - 0
abstract:
  A:
  - - 0
  B:
  - - 1
  C:
  - - 1
epsilon: 0.5
input_bound: 1.0
controller:
  type: piecewise_gain
  thresholds:
  - 1.0
  - 2.5
  gains:
  - 0.22
  - 0.15
  - 0.12
initial:
  x:
  - 5.0
  - -0.6
  - 0.0
  xhat:
  - 5.0
simulation:
  duration: 30
  mode: continuous
  output_step: 0.02
  step: 0.02
budget:
  rbar_max: 0.19299457972869546
certificate:
  M:
  - - 3.180086181089365
    - 2.832551137846359
    - 1.4433137903321338
  - - 2.832551137846359
    - 3.7368997625046303
    - 1.7274970695720822
  - - 1.4433137903321338
    - 1.7274970695720822
    - 1.3413106967269806
  K:
  - - -1.4188485922359204
    - -3.0326880529729987
    - -1.931875734481656
  a1: 1.2866305315246365
  P:
  - - 1.0
  - - 0.0
  - - 0.0
  Q:
  - - 0.0
  R:
  - - 0.0
  S:
  - - 0.0
  - - 1.0
  - - 0.0
