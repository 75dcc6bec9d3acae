# Gallery 1 (synthesis spec): a triple integrator (jerk-driven axis) refined from a single integrator
# (a velocity-commanded axis). `gaas synthesize` of this file wrote triple_integrator.yaml.
name: triple_integrator
description: >-
  Jerk-driven axis (position, velocity, acceleration; y = position) refined from a single
  integrator x̂' = û; û = −k̂(x̂) x̂ with a gain schedule that jumps at x̂ = 2.5 and x̂ = 1.
concrete:
  A: [[0, 1, 0], [0, 0, 1], [0, 0, 0]]
  B: [[0], [0], [1]]
  C: [[1, 0, 0]]
abstract:
  A: [[0]]
  B: [[1]]
  C: [[1]]
epsilon: 0.5
input_bound: 1.0
synthesis:
  objective: max_rate
  drift_fraction: 0.6     # 2 r̄max/a1 = 0.3 for drift, 0.2 of ε left for the two jumps
  a1_range: [0.01, 100]
controller:
  type: piecewise_gain
  thresholds: [1.0, 2.5]
  gains: [0.22, 0.15, 0.12]   # jumps of k̂ x̂: 0.07 at x̂ = 1, 0.075 at x̂ = 2.5
initial:
  x: [5.0, -0.6, 0.0]     # = P x̂(0) + S û(0): moving at the commanded velocity, V_g(0) = 0
  xhat: [5.0]
simulation:
  duration: 30
  mode: continuous
  output_step: 0.02
  step: 0.02              # sampled mode and the live lockstep run: 1500 steps
