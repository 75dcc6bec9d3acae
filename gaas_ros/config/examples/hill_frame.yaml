# Gallery 4: spacecraft relative motion in the Hill frame (m = 2 thrust axes) refined from two single
# integrators (m_r = 2); certificate by `gaas synthesize hill_frame_synthesis.yaml -o hill_frame.yaml`.
# û: a two-leg approach to the target with two admitted jumps.
name: hill_frame
description: 'Hill frame, time in units of 1/n (n the target''s mean motion): x''''
  = 3x + 2y'' + u1, y'''' = −2x'' + u2, state [x, y, x'', y''], y = (x, y). Abstract
  p̂'' = û in the plane: an approach to the target along two legs, with a small admitted
  jump of û at the start and at the end.'
concrete:
  A:
  - - 0
    - 0
    - 1
    - 0
  - - 0
    - 0
    - 0
    - 1
  - - 3
    - 0
    - 0
    - 2
  - - 0
    - 0
    - -2
    - 0
  B:
  - - 0
    - 0
  - - 0
    - 0
  - - 1
    - 0
  - - 0
    - 1
  C:
  - - 1
    - 0
    - 0
    - 0
  - - 0
    - 1
    - 0
    - 0
abstract:
  A:
  - - 0
    - 0
  - - 0
    - 0
  B:
  - - 1
    - 0
  - - 0
    - 1
  C:
  - - 1
    - 0
  - - 0
    - 1
epsilon: 0.3
input_bound: 10.0
abstract_bounds:
  xhat_max: 2.0
  uhat_max: 0.5
controller:
  type: profile
  knots:
  - t: 1
    u:
    - 0
    - 0
  - t: 1
    u:
    - 0
    - -0.15
  - t: 2
    u:
    - 0
    - -0.4
  - t: 4
    u:
    - 0
    - -0.4
  - t: 5
    u:
    - -0.4
    - 0
  - t: 8
    u:
    - -0.4
    - 0
  - t: 9
    u:
    - -0.15
    - 0
  - t: 9
    u:
    - 0
    - 0
initial:
  x:
  - 1.5
  - 1.2
  - 0
  - 0
  xhat:
  - 1.5
  - 1.2
simulation:
  duration: 12
  mode: continuous
  output_step: 0.01
  step: 0.01
budget:
  rbar_max: 0.44999999999999996
certificate:
  M:
  - - 3.220774769463791
    - -0.0345915307196453
    - 0.6382614822842017
    - 0.23564878038194653
  - - -0.0345915307196453
    - 3.256117401402543
    - -0.24286954473834188
    - 0.6340373464896087
  - - 0.6382614822842017
    - -0.24286954473834188
    - 0.2542055686242203
    - 2.73010388760744e-10
  - - 0.23564878038194653
    - 0.6340373464896087
    - 2.73010388760744e-10
    - 0.254205560832597
  K:
  - - -13.809922716988396
    - 5.07663499977393
    - -5.013308335954122
    - 0.012413329375473414
  - - -4.924409214797613
    - -10.907044008276761
    - 0.01599182738213408
    - -4.996691417387395
  a1: 5.0
  P:
  - - 0.9999999999999992
    - 0.0
  - - 0.0
    - 1.0
  - - 0.0
    - 0.0
  - - 0.0
    - 0.0
  Q:
  - - -3.0
    - 0.0
  - - 0.0
    - 0.0
  R:
  - - 0.0
    - -1.999999999999998
  - - 1.9999999999999971
    - 0.0
  S:
  - - 0.0
    - 0.0
  - - 0.0
    - 0.0
  - - 0.9999999999999988
    - 0.0
  - - 0.0
    - 1.0000000000000004
