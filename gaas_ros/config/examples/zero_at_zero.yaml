# Gallery 3: a spring-mounted mass with a velocity sensor (invariant zero at s = 0), so the Remark's exact
# R, S does not exist and r̄2 > 0; certificate and ε by `gaas synthesize zero_at_zero_synthesis.yaml -o
# zero_at_zero.yaml` (min_epsilon for ‖dû/dt‖ ≤ 0.5: the least ε it can certify). No room for jumps.
name: zero_at_zero
description: 'Mass m = 1 on a spring k = 1 with damper c = 0.5, force input, y = velocity:
  G(s) = s/(s² + 0.5 s + 1) has a zero at s = 0 (a constant velocity needs an ever-growing
  force). Abstract v̂'' = −v̂ + û; û is a smooth there-and-back velocity command.'
concrete:
  A:
  - - 0
    - 1
  - - -1
    - -0.5
  B:
  - - 0
  - - 1
  C:
  - - 0
    - 1
abstract:
  A:
  - - -1
  B:
  - - 1
  C:
  - - 1
epsilon: 1.0471217420838805
input_bound: 5.0
abstract_bounds:
  xhat_max: 1.0
  uhat_max: 1.0
controller:
  type: profile
  knots:
  - t: 0
    u:
    - 0
  - t: 2
    u:
    - 0.8
  - t: 6
    u:
    - 0.8
  - t: 10
    u:
    - -0.8
  - t: 14
    u:
    - -0.8
  - t: 16
    u:
    - 0
initial:
  x:
  - 0
  - 0
  xhat:
  - 0
simulation:
  duration: 20
  mode: continuous
  output_step: 0.02
  step: 0.02
certificate:
  M:
  - - 191.00563672874324
    - 188.21657459408777
  - - 188.21657459408777
    - 186.46823931749427
  K:
  - - -18.9410493110984
    - -20.25975154522962
  a1: 2.016735358085967
  P:
  - - -0.9999999999999999
  - - 1.0
  Q:
  - - -1.5000000000000002
  R:
  - - -2.483985833782347e-13
  S:
  - - 0.006202744736411217
  - - 0.0
