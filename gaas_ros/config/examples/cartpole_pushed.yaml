# Gallery 5, pushed: cartpole.yaml (same certificate) with plant.push, a constant 0.02 N on the pole from t = 10 s.
# The assumption monitor flags the first step after the push (realized mismatch 0.080 > w̄ = 0.015); V_g
# exceeds ε 0.416 s later (docs/mujoco.md).
name: cartpole_pushed
description: 'The cart-pole of cartpole.yaml with a constant 0.02 N push on the pole
  (x direction, at its centre of mass, data.xfrc_applied) from t = 10 s: a mismatch
  beyond the declared w̄ on purpose.'
concrete:
  A:
  - - 0.0
    - 0.0
    - 1.0
    - 0.0
  - - 0.0
    - 0.0
    - 0.0
    - 1.0
  - - 0.0
    - -0.6999812084670759
    - 0.0
    - 0.0
  - - 0.0
    - 25.665977643805615
    - 0.0
    - 0.0
  B:
  - - 0.0
  - - 0.0
  - - 0.973958039891353
  - - -2.378461462682951
  C:
  - - 1.0
    - 0.0
    - 0.0
    - 0.0
  - - 0.0
    - 5.0
    - 0.0
    - 0.0
abstract:
  A:
  - - 0.0
  B:
  - - 1.0
  C:
  - - 1.0
  - - 0.0
epsilon: 0.2
input_bound: 5.0
disturbance:
  bound: 0.015
plant:
  type: mujoco
  model: ../models/cartpole.xml
  state:
  - slider
  - hinge
  input:
  - push
  push:
    body: pole
    force:
    - 0.02
    - 0.0
    - 0.0
    after: 10.0
controller:
  type: profile
  knots:
  - t: 0
    u:
    - 0
  - t: 4
    u:
    - 0.03
  - t: 8
    u:
    - 0.03
  - t: 12
    u:
    - 0
  - t: 14
    u:
    - 0
  - t: 18
    u:
    - -0.03
  - t: 22
    u:
    - -0.03
  - t: 26
    u:
    - 0
initial:
  x:
  - 0
  - 0
  - 0
  - 0
  xhat:
  - 0
simulation:
  duration: 30
  mode: sampled
  step: 0.002
budget:
  rbar_max: 0.1842372324416822
certificate:
  M:
  - - 31.58775918246655
    - 28.94694398740228
    - 16.94132852502541
    - 7.343155449625041
  - - 28.94694398740228
    - 61.8215628591309
    - 21.20222976187305
    - 9.417414135247729
  - - 16.94132852502541
    - 21.20222976187305
    - 12.301725503715055
    - 5.361055210802456
  - - 7.343155449625041
    - 9.417414135247729
    - 5.361055210802456
    - 2.451317074252999
  K:
  - - 50.26711226212191
    - 184.02059630832312
    - 46.56075917894174
    - 21.649529366062744
  a1: 3.070620540694703
  P:
  - - 1.0
  - - 0.0
  - - 0.0
  - - 0.0
  Q:
  - - 0.0
  R:
  - - 0.0
  S:
  - - 0.0
  - - 0.0
  - - 1.0
  - - 0.0
