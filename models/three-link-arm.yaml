# The three-link planar arm of the notebook (docs/notebooks/own_diagram.md), run by the
# saturated RISE law alone: a scenario states only what it runs. Its joints follow from the
# model; what the notebook sets is set here, and nothing of the paper's arm is inherited.
# `compare` adds the PID with its fair gains (the saturated RISE loop's speed) and leaves out
# the adaptive law (its regressor is the planar two-link arm's).
name: three-link-arm
model: three_link_arm.urdf
duration_s: 10.0
steady_state_from_s: 5.0
# Well off the trajectory's start (q_d(0) = 20 deg on every joint).
initial_position_deg: [60.0, -60.0, 45.0]
trajectory:
  offset_deg: [20.0, 20.0, 20.0]
  amplitude_deg: [30.0, 30.0, 30.0]
  frequency_rad_s: [1.5, 1.5, 1.5]
  ramp_per_s3: [0.5, 0.5, 0.5]
torque_limits_nm: [20.0, 10.0, 5.0]
# Coulomb and viscous friction on every joint (the other terms left out: none).
friction:
  coulomb_nm: [0.2, 0.2, 0.2]
  viscous_nm_s_per_rad: [0.1, 0.1, 0.1]
controllers:
  saturated-rise:
    gains:
      alpha1: [6.0, 6.0, 6.0]
      alpha2: [8.0, 8.0, 8.0]
      alpha3: [45.0, 45.0, 45.0]
      gamma1: [40.0, 40.0, 40.0]
      gamma2: [20.0, 20.0, 20.0]
      beta: [3.0, 3.0, 3.0]
