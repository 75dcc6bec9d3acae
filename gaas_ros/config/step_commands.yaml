# Case study 1's systems and the paper's certificate, driven by an abstract controller that commands
# û = −2 on [5 s, 20 s) and 0 otherwise: two jumps of 2, about forty times the 0.0486 Cor. 4.3 admits
# at the start. With `--governor off` ‖y − ŷ‖ reaches 0.83 > ε; the governor (spread, with the margin
# measured from V_g) keeps every jump admissible, ‖y − ŷ‖ ≤ ε, and reaches û = −2 six seconds later.
# `gaas compare config/step_commands.yaml --against governor --plot out`.
name: step_commands
description: Case study 1 systems and certificate; the abstract controller commands
  û = −2 from t = 5 to 20 s (steps of 2, forty times what Cor. 4.3 admits).
concrete:
  A:
  - [0, 1]
  - [0, 0]
  B:
  - [0]
  - [1]
  C:
  - [1, 0]
abstract:
  A:
  - [0]
  B:
  - [1]
  C:
  - [1]
epsilon: 0.5
input_bound: 0.569
abstract_bounds: {xhat_max: 40.1, uhat_max: 2.0}
budget: {rbar_max: 0.1}
certificate:
  M:
  - [3.9544, 1.1805]
  - [1.1805, 4.2262]
  K:
  - [-1.3298, -1.4108]
  a1: 0.5
controller:
  type: profile
  knots:
  - t: 0
    u: [0.0]
  - t: 5
    u: [0.0]
  - t: 5
    u: [-2.0]
  - t: 20
    u: [-2.0]
  - t: 20
    u: [0.0]
initial:
  x: [40.0, 0.0]
  xhat: [40.1]
governor: {policy: spread, margin: measured}   # ω restarted from the measured V_g(t_k)
simulation: {duration: 120, mode: sampled, step: 0.1}
