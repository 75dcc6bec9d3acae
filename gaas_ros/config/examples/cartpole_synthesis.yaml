# Gallery 5 (synthesis spec): a cart-pole in MuJoCo (config/models/cartpole.xml), the pole upright, refined from
# a single integrator: the cart's position planned as p̂' = û. `gaas linearize` gave A, B (central differences
# of MuJoCo's qacc at qpos0, docs/mujoco.md); `gaas synthesize` wrote cartpole.yaml. disturbance.bound is at least
# 1.5 × the largest ‖f(x, u) − A x − B u‖ sampled on the certified set V_g ≤ ε with u = u_g
# (linearize.certified_mismatch): an estimate, not a proof, which the assumption monitor tests at every step.
name: cartpole
description: >-
  Cart-pole (cart 1 kg, pole 0.1 kg × 0.6 m) stepped by MuJoCo, x = (cart position, pole angle, their rates),
  u = force on the cart [N], y = (cart position, 5 × pole angle). Abstract p̂' = û with ŷ = (p̂, 0): the cart
  glides 0.24 m and back while the pole stays upright, ‖y − ŷ‖ ≤ ε bounding both.
concrete:
  A: [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, -0.6999812084670759, 0.0, 0.0],
      [0.0, 25.665977643805615, 0.0, 0.0]]
  B: [[0.0], [0.0], [0.973958039891353], [-2.378461462682951]]
  C: [[1.0, 0.0, 0.0, 0.0], [0.0, 5.0, 0.0, 0.0]]   # the angle's weight 5: V_g ≤ ε keeps |θ| ≤ ε/5
abstract:
  A: [[0.0]]
  B: [[1.0]]
  C: [[1.0], [0.0]]
epsilon: 0.2
input_bound: 5.0
disturbance:
  bound: 0.015            # E = I: w = f(x, u) − A x − B u, the linearization's mismatch
plant:
  type: mujoco
  model: ../models/cartpole.xml
  state: [slider, hinge]
  input: [push]
synthesis:
  objective: max_rate
  drift_fraction: 0.6
  a1_range: [0.5, 10]
  a1_grid: 5
controller:
  type: profile
  knots:
    - {t: 0, u: [0]}
    - {t: 4, u: [0.03]}
    - {t: 8, u: [0.03]}
    - {t: 12, u: [0]}
    - {t: 14, u: [0]}
    - {t: 18, u: [-0.03]}
    - {t: 22, u: [-0.03]}
    - {t: 26, u: [0]}
initial:
  x: [0, 0, 0, 0]
  xhat: [0]
simulation:
  duration: 30
  mode: sampled
  step: 0.002
