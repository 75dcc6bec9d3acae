# Case study 1's systems with ε = 0.5 and b = 0.5690, certificate synthesized to admit the
# fastest abstract input (‖dû/dt‖) under the exact input bound; driven by a ramp at 0.25.
name: case_study_1_synthesis
description: >-
  Synthesis beats the paper's hand-picked certificate: maximise the admissible ‖dû/dt‖ for
  the double integrator / single integrator pair, then drive it with a ramp at 0.25.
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
synthesis:
  objective: max_rate
  a1_range: [0.01, 100]
controller:
  type: ramp
  slope: 0.25
  until: 40
initial:
  x: [0.0, 0.0]
  xhat: [0.0]
simulation:
  duration: 60
  mode: continuous
  output_step: 0.01
