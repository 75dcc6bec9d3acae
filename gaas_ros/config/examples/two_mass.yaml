# Gallery 2: two masses, spring and damper, force on mass 1, y = the load's position (mass 2), refined
# from a double integrator (n_r = 2); certificate by `gaas synthesize two_mass_synthesis.yaml -o two_mass.yaml`.
# û is a rest-to-rest acceleration profile with two admitted jumps.
name: two_mass
description: 'Flexible transmission: m1 = m2 = 1 kg, spring k = 4 N/m, damper c =
  0.4 N s/m, force u on the driven mass 1, y = position of the load (mass 2), x =
  [p1, v1, p2, v2]. The abstract model is the rigid body x̂ = [p̂, v̂], x̂'''' = û;
  û is a rest-to-rest acceleration profile with two admitted jumps.'
concrete:
  A:
  - - 0
    - 1
    - 0
    - 0
  - - -4
    - -0.4
    - 4
    - 0.4
  - - 0
    - 0
    - 0
    - 1
  - - 4
    - 0.4
    - -4
    - -0.4
  B:
  - - 0
  - - 1
  - - 0
  - - 0
  C:
  - - 0
    - 0
    - 1
    - 0
abstract:
  A:
  - - 0
    - 1
  - - 0
    - 0
  B:
  - - 0
  - - 1
  C:
  - - 1
    - 0
epsilon: 0.2
input_bound: 5.0
abstract_bounds:
  uhat_max: 1.0
controller:
  type: profile
  knots:
  - t: 1
    u:
    - 0
  - t: 1
    u:
    - 0.15
  - t: 2
    u:
    - 0.6
  - t: 3
    u:
    - 0.6
  - t: 5
    u:
    - -0.6
  - t: 6
    u:
    - -0.6
  - t: 7
    u:
    - -0.15
  - t: 7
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
  - 0
simulation:
  duration: 12
  mode: continuous
  output_step: 0.01
  step: 0.01
budget:
  rbar_max: 0.1739903631948683
certificate:
  M:
  - - 0.8077139161948377
    - 0.2053656797316287
    - 0.33436953981210005
    - 0.5594831124030134
  - - 0.2053656797316287
    - 0.10292105738882114
    - 0.11937157253232285
    - 0.22390753659858043
  - - 0.33436953981210005
    - 0.11937157253232285
    - 1.4540539647625026
    - 0.5555151888128635
  - - 0.5594831124030134
    - 0.22390753659858043
    - 0.5555151888128635
    - 0.7657736001543901
  K:
  - - -11.178539032282774
    - -3.554108947335489
    - 1.3554088625999081
    - -5.235796003235983
  a1: 2.1748795399358536
  P:
  - - 0.9999999999999998
    - 0.0
  - - 0.0
    - 0.9999999999999998
  - - 0.9999999999999997
    - 0.0
  - - 0.0
    - 1.0
  Q:
  - - 0.0
    - 0.0
  R:
  - - 2.0
  S:
  - - 0.24999999999999956
  - - 0.0
  - - 0.0
  - - 0.0
