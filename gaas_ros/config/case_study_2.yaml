# The paper's comparison (Section 5, Figs. 3-4): a ramp û = 0.02 t up to t = 50, then 1.
# gAAS keeps ‖y − ŷ‖ ≤ 0.5; the Girard & Pappas 2009 refinement (S = 0) does not.
name: case_study_2
description: >-
  Paper Section 5, Figs. 3-4: û = 0.02 t on [0, 50], then 1; gAAS against the baseline of
  Girard & Pappas 2009 with the same M, K.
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
  xhat_max: 100.0     # x̂ rises from 40.1 to 40.1 + 25 + (T − 50)
  uhat_max: 1.0       # ‖û‖ ≤ 1, as in the paper
budget:
  rbar_max: 0.1
certificate:
  M: [[3.9544, 1.1805], [1.1805, 4.2262]]
  K: [[-1.3298, -1.4108]]
  a1: 0.5
controller:
  type: ramp
  slope: 0.02
  until: 50
initial:
  x: [40.0, 0.0]
  xhat: [40.1]
  uhat: [0.0]
simulation:
  duration: 100
  mode: continuous
  output_step: 0.05
  step: 0.05          # sampled mode and the live lockstep run
