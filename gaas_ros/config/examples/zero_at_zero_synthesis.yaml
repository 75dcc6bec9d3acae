# Gallery 3 (synthesis spec): a spring-mounted mass whose velocity is measured (an invariant zero at
# s = 0), refined from a first-order velocity model. The Remark's exact R, S does not exist, r̄2 > 0;
# with ε given, max_rate synthesis is infeasible, so this asks for the least ε admitting ‖dû/dt‖ ≤ 0.5.
name: zero_at_zero
description: >-
  Mass m = 1 on a spring k = 1 with damper c = 0.5, force input, y = velocity: G(s) = s/(s² + 0.5 s + 1)
  has a zero at s = 0 (a constant velocity needs an ever-growing force). Abstract v̂' = −v̂ + û;
  û is a smooth there-and-back velocity command.
concrete:
  A: [[0, 1], [-1, -0.5]]
  B: [[0], [1]]
  C: [[0, 1]]
abstract:
  A: [[-1]]
  B: [[1]]
  C: [[1]]
epsilon: 1.0              # replaced by the synthesized ε
input_bound: 5.0
abstract_bounds:
  xhat_max: 1.0           # |v̂| ≤ max |û| from v̂(0) = 0; Q ≠ 0 enters the input bound
  uhat_max: 1.0           # r̄2 > 0: r̄2 ‖û‖ enters the budget
synthesis:
  objective: min_epsilon
  rate: 0.5
  a1_range: [0.01, 100]
controller:
  type: profile
  knots:
    - {t: 0, u: [0]}
    - {t: 2, u: [0.8]}
    - {t: 6, u: [0.8]}
    - {t: 10, u: [-0.8]}
    - {t: 14, u: [-0.8]}
    - {t: 16, u: [0]}
initial:
  x: [0, 0]
  xhat: [0]
simulation:
  duration: 20
  mode: continuous
  output_step: 0.02
  step: 0.02              # 1000 lockstep steps
