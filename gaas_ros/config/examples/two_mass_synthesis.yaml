# Gallery 2 (synthesis spec): two masses joined by a spring and a damper, force on mass 1, output the
# position of mass 2 (the load), refined from a double integrator. `gaas synthesize` wrote two_mass.yaml.
name: two_mass
description: >-
  Flexible transmission: m1 = m2 = 1 kg, spring k = 4 N/m, damper c = 0.4 N s/m, force u on the
  driven mass 1, y = position of the load (mass 2), x = [p1, v1, p2, v2]. The abstract model is the
  rigid body x̂ = [p̂, v̂], x̂'' = û; û is a rest-to-rest acceleration profile with two admitted jumps.
concrete:
  A: [[0, 1, 0, 0], [-4, -0.4, 4, 0.4], [0, 0, 0, 1], [4, 0.4, -4, -0.4]]
  B: [[0], [1], [0], [0]]
  C: [[0, 0, 1, 0]]
abstract:
  A: [[0, 1], [0, 0]]
  B: [[0], [1]]
  C: [[1, 0]]
epsilon: 0.2
input_bound: 5.0
abstract_bounds:
  uhat_max: 1.0           # R = m1 + m2 ≠ 0 enters the input bound
synthesis:
  objective: max_rate
  drift_fraction: 0.8
  a1_range: [0.01, 100]
controller:
  type: profile
  knots:                  # odd about t = 4: the load ends at rest
    - {t: 1, u: [0]}
    - {t: 1, u: [0.15]}
    - {t: 2, u: [0.6]}
    - {t: 3, u: [0.6]}
    - {t: 5, u: [-0.6]}
    - {t: 6, u: [-0.6]}
    - {t: 7, u: [-0.15]}
    - {t: 7, u: [0]}
initial:
  x: [0, 0, 0, 0]
  xhat: [0, 0]
simulation:
  duration: 12
  mode: continuous
  output_step: 0.01
  step: 0.01              # 1200 lockstep steps
