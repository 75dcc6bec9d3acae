# Case study 1 with the abstract controller's gain k̂ ten times the paper's: û jumps by 0.09, 0.14
# and 0.2 at x̂ = 30, 20, 10, two to four times the 0.0486 that Cor. 4.3 admits. The abstract planner's
# jump governor (default spread) makes these jumps admissible; `--governor off` shows the violations.
name: aggressive_gain
description: >-
  Case study 1 (double integrator refined from a single integrator, the paper's certificate) with
  k̂ ten times larger: jumps of û beyond the Corollary's allowance, limited by the governor.
concrete:
  A: [[0, 1], [0, 0]]
  B: [[0], [1]]
  C: [[1, 0]]
abstract:
  A: [[0]]
  B: [[1]]
  C: [[1]]
epsilon: 0.5
input_bound: 0.5690
abstract_bounds:
  xhat_max: 40.1
  uhat_max: 1.0
budget:
  rbar_max: 0.1
certificate:
  M: [[3.9544, 1.1805], [1.1805, 4.2262]]
  K: [[-1.3298, -1.4108]]
  a1: 0.5
controller:
  type: piecewise_gain
  component: 0
  thresholds: [10, 20, 30]
  gains: [0.04, 0.02, 0.013, 0.01]   # ten times the paper's k̂
initial:
  x: [40.0, -0.401]   # at the abstract velocity û(0) = −0.401, so V_g(t0) is small
  xhat: [40.1]
  uhat: [-0.401]
governor: spread      # off | clip | spread, or {policy: spread, margin: apriori | measured}
simulation:
  duration: 150
  mode: sampled
  step: 0.1
