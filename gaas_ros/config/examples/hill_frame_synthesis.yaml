# Gallery 4 (synthesis spec): in-plane relative motion of a spacecraft near a target in a circular orbit
# (Clohessy–Wiltshire / Hill equations; m = 2 thrust axes) refined from two single integrators
# (m_r = 2 velocity commands). `gaas synthesize` wrote hill_frame.yaml.
name: hill_frame
description: >-
  Hill frame, time in units of 1/n (n the target's mean motion): x'' = 3x + 2y' + u1, y'' = −2x' + u2,
  state [x, y, x', y'], y = (x, y). Abstract p̂' = û in the plane: an approach to the target along two
  legs, with a small admitted jump of û at the start and at the end.
concrete:
  A: [[0, 0, 1, 0], [0, 0, 0, 1], [3, 0, 0, 2], [0, 0, -2, 0]]
  B: [[0, 0], [0, 0], [1, 0], [0, 1]]
  C: [[1, 0, 0, 0], [0, 1, 0, 0]]
abstract:
  A: [[0, 0], [0, 0]]
  B: [[1, 0], [0, 1]]
  C: [[1, 0], [0, 1]]
epsilon: 0.3
input_bound: 10.0
abstract_bounds:
  xhat_max: 2.0           # Q = [[−3, 0], [0, 0]] cancels the tidal term 3x: ‖Q‖ x̂max enters the input bound
  uhat_max: 0.5           # R cancels the Coriolis term: ‖R‖ ûmax too
synthesis:
  objective: max_rate
  drift_fraction: 0.6
  a1_range: [0.01, 5]     # the admissible rate is nearly flat in a1 beyond 5 (0.899 at a1 = 14), while
                          # ‖K‖ grows sevenfold and the jump allowance falls from 0.24 to 0.09
controller:
  type: profile
  knots:
    - {t: 1, u: [0, 0]}
    - {t: 1, u: [0, -0.15]}
    - {t: 2, u: [0, -0.4]}
    - {t: 4, u: [0, -0.4]}
    - {t: 5, u: [-0.4, 0]}
    - {t: 8, u: [-0.4, 0]}
    - {t: 9, u: [-0.15, 0]}
    - {t: 9, u: [0, 0]}
initial:
  x: [1.5, 1.2, 0, 0]
  xhat: [1.5, 1.2]
simulation:
  duration: 12
  mode: continuous
  output_step: 0.01
  step: 0.01              # 1200 lockstep steps
