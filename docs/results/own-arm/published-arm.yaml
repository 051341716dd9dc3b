# The scenario of the documentation's "Bring your own arm": the arm that
#   satrise-drake urdf --p 3.473 0.196 0.242 --out docs/results/own-arm/published_arm.urdf
# writes, run by
#   satrise-drake simulate --scenario docs/results/own-arm/published-arm.yaml --out docs/results/own-arm/run
name: published-arm
model: published_arm.urdf
duration_s: 10.0
steady_state_from_s: 5.0
# The paper's start, a full turn off the trajectory.
initial_position_deg: [360.0, -180.0]
# tau = M(q) u with |u_i| <= gamma1_i = (52, 13) rad/s^2 asks at most
# (p1 + 2 p3) 52 + (p2 + p3) 13 = 212 N m and (p2 + p3) 52 + p2 13 = 25 N m.
torque_limits_nm: [250.0, 40.0]
# The paper's trajectory and gains (section VI), stated: a scenario's fields follow its arm,
# so a new arm is held at home and has no gains until they are given (or `design` proposes
# them).
trajectory:
  offset_deg: [45.0, 45.0]
  amplitude_deg: [60.0, 60.0]
  frequency_rad_s: [2.0, 2.0]
  ramp_per_s3: [0.01, 0.01]
controllers:
  saturated-rise:
    gains:
      alpha1: [6.2, 6.0]
      alpha2: [8.0, 11.0]
      alpha3: [45.0, 45.0]
      gamma1: [52.0, 13.0]
      gamma2: [22.0, 19.0]
      beta: [3.8, 3.8]
