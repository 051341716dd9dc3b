# The Universal Robots UR5 of the example-robot-data package (see panda.yaml for where its
# files are), loaded from its own URDF as published: 6 revolute joints, effort limits 150 x3
# and 28 x3 N m, its own fixed joint to the world, gravity on, no collision meshes.
#
# A ramped sine about a home pose with the forearm level, so the arm starts at rest on the
# trajectory; the saturated RISE gains are what `satrise-drake design --scenario ur5`
# proposes (a test checks they still are), with gravity feedforward. The friction is
# illustrative, not an identification of the UR5.
name: ur5
model: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
trajectory:
  home_deg: [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
  offset_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  amplitude_deg: [30.0, 20.0, 20.0, 30.0, 30.0, 30.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
friction:
  coulomb_nm: [1.0, 1.0, 1.0, 0.3, 0.3, 0.3]
  viscous_nm_s_per_rad: [0.5, 0.5, 0.5, 0.1, 0.1, 0.1]
simulation:
  # Sign switches located to 0.5 ms (the default 0.1 ms isolates seven joints' switches
  # four times as finely, at a quarter of the speed: measured on the Panda, 0.12x against
  # 0.49x real time, steady-state errors 0.0003-0.0017 deg against 0.0003-0.008 deg).
  switch_resolution_s: 5.0e-4
controllers:
  saturated-rise:
    gains:
      alpha1: [5.105, 2.31, 9.514, 6.855, 6.618, 12.49]
      alpha2: [11.87, 5.401, 22.23, 15.92, 15.26, 31.83]
      alpha3: [67.24, 30.61, 126, 90.19, 86.46, 180.4]
      gamma1: [26.42, 11.9, 48.86, 35.52, 34.64, 56.92]
      gamma2: [3.144, 1.416, 5.714, 4.227, 4.194, 5.408]
      beta: [1.018, 0.7051, 0.1846, 0.523, 1.588, 7.215]
