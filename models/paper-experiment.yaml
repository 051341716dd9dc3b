# The experiment of section VI: a two-link direct-drive arm starting a full turn away from
# q_d(0), tracking q_d1 = q_d2 = (45 + 60 sin 2t)(1 - exp(-0.01 t^3)) deg under
# |tau_1| <= 60, |tau_2| <= 15 N m, with the paper's gains.
#
# The friction's levels are the lab's published testbed shape scaled to reproduce the paper's
# RMS torques (docs/equations.md, "Friction"); its rates were never published. They are chosen so that the
# paper's own hypotheses hold: section VI states that its friction satisfies Assumption 1 and
# that the gains meet the sufficient condition (24). With Coulomb and Stribeck rates 5 and
# 1.25 s/rad, the friction's rate of change near a velocity reversal is about 190 rad/s^3 on
# joint 1 (in acceleration units), within beta gamma1 = 198; `paper-experiment-sharp-friction`
# (20 s/rad, about 700 rad/s^3) is the same arm outside Theorem 1.
name: paper-experiment
model: two_link_arm.urdf
duration_s: 30.0
steady_state_from_s: 10.0
initial_position_deg: [360.0, -180.0]
initial_velocity_deg_s: [0.0, 0.0]
trajectory:
  offset_deg: [45.0, 45.0]
  amplitude_deg: [60.0, 60.0]
  frequency_rad_s: [2.0, 2.0]
  ramp_per_s3: [0.01, 0.01]
torque_limits_nm: [60.0, 15.0]
# The shape of the lab's published testbed friction, scaled per joint (0.8729, 0.2705) by
# examples/calibrate_friction.py so that this run's steady-state RMS torques match the
# paper's 14.34 and 1.19 N m (see docs/equations.md, "Friction"). The controller does not know it.
friction:
  stribeck_nm: [1.475, 0.1271]
  stribeck_fast_s_per_rad: [5.0, 5.0]
  stribeck_slow_s_per_rad: [1.25, 1.25]
  coulomb_nm: [7.376, 0.6357]
  coulomb_sharpness_s_per_rad: [5.0, 5.0]
  viscous_nm_s_per_rad: [4.626, 0.2976]
simulation:
  # Drake's SimulatorConfig.
  simulator:
    integration_scheme: runge_kutta3
    accuracy: 1.0e-4
    max_step_size: 2.0e-3
    use_error_control: true
  switch_resolution_s: 1.0e-4
  log_period_s: 1.0e-3
# The controllers' blocks, by registered name (a scenario states what it runs).
controllers:
  saturated-rise:
    gains:
      alpha1: [6.2, 6.0]
      alpha2: [8.0, 11.0]
      alpha3: [45.0, 45.0]
      gamma1: [52.0, 13.0]
      gamma2: [22.0, 19.0]
      beta: [3.8, 3.8]
    projection:
      coordinates: tanh
      e_f_bound: .inf
      v_bound: .inf
    sign_mode: witness
  # The baselines' fair gains, found by `satrise-drake tune --controller NAME` (its compass
  # search): the lowest steady-state RMS error with each joint's linearised loop no faster than
  # the saturated RISE law's with the paper's gains (45.3 and 26.8 rad/s); see docs/comparison.md,
  # "Fair gains".
  pid-antiwindup:
    # poles (s + w)^3, w = 45.26 and 26.84 rad/s
    kp: [5894.01, 174.288]
    ki: [88930.4, 1559.22]
    kd: [130.212, 6.49394]
  adaptive-bounded:
    # slopes near zero: natural frequency 45.26 and 26.84 rad/s, critically damped
    kp: [22.6281, 2.82389]
    kv: [8.32442, 7.67612]
    lambda_p: [86.8243, 20.5731]
    lambda_v: [10.4281, 0.563995]
    alpha: [100.0, 100.0]
    gamma: [54.5982, 5.45982, 5.45982, 272.991, 27.2991]
    theta_lower: [0.5, 0.045, 0.0, 0.0, 0.0]
    theta_upper: [1.6, 0.135, 0.02, 10.0, 1.5]
