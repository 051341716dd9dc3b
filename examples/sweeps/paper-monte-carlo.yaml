# A Monte Carlo sweep of the paper experiment: 34 random cases x 3 controllers = 102 runs.
#   satrise-drake sweep --config examples/sweeps/paper-monte-carlo.yaml --out out/sweep --workers 2
# Each case draws the initial position of both joints around the paper's (360, -180) deg
# and scales the friction levels per kind (Coulomb, viscous, Stribeck) by +-25 %; the runs
# are 20 s long, steady state from 10 s.
base: paper-experiment
controllers: [pid-antiwindup, adaptive-bounded, saturated-rise]
duration_s: 20.0
steady_state_from_s: 10.0
samples: 34
seed: 2014
parameters:
  - {path: "initial_position_deg[0]", uniform: [180.0, 540.0]}
  - {path: "initial_position_deg[1]", uniform: [-360.0, 0.0]}
  - {path: friction.coulomb_nm, scale: true, uniform: [0.75, 1.25]}
  - {path: friction.viscous_nm_s_per_rad, scale: true, uniform: [0.75, 1.25]}
  - {path: friction.stribeck_nm, scale: true, uniform: [0.75, 1.25]}
