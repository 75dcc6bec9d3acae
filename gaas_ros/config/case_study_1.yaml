# The paper's case study (Section 5, Fig. 2): a double integrator refined from a single
# integrator under the paper's hand-picked certificate, with a discontinuous abstract controller.
name: case_study_1
description: >-
  Paper Section 5, Fig. 2: double integrator (position, velocity) refined from a single
  integrator; û = −k̂(x̂) x̂ with a piecewise-constant gain, so û jumps at x̂ = 30, 20, 10.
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
  xhat_max: 40.1      # x̂ decreases from x̂(0) = 40.1 towards 0
  uhat_max: 1.0
budget:
  rbar_max: 0.1       # the paper's split: 2 r̄max/a1 = 0.4 for drift, 0.1 of ε left for jumps
certificate:          # the paper's M, K, a1; P, Q, R, S computed (P = [1; 0], S = [0; 1], Q = R = 0)
  M: [[3.9544, 1.1805], [1.1805, 4.2262]]
  K: [[-1.3298, -1.4108]]
  a1: 0.5
controller:
  type: piecewise_gain
  component: 0
  thresholds: [10, 20, 30]
  gains: [0.004, 0.002, 0.0013, 0.001]   # k̂ on x̂ < 10, [10, 20), [20, 30), [30, x̂(0)]
initial:
  x: [40.0, 0.0]      # p(0) = 40 at rest
  xhat: [40.1]
  uhat: [-0.0401]     # = −k̂ x̂(0), checked against the controller
simulation:
  duration: 1200
  mode: continuous
  output_step: 0.5
  step: 0.1           # sampled mode and the live lockstep run (gaas launch)
