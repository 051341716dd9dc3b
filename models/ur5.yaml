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
      alpha1: [4.899, 2.218, 9.13, 6.645, 6.48, 12.49]
      alpha2: [11.07, 5.043, 20.73, 15.1, 14.73, 28.34]
      alpha3: [62.73, 28.58, 117.5, 85.59, 83.47, 160.6]
      gamma1: [26.4, 11.89, 48.82, 35.5, 34.61, 66.83]
      gamma2: [3.367, 1.516, 6.119, 4.449, 4.339, 8.376]
      beta: [1.032, 0.7219, 0.1859, 0.5266, 1.598, 6.198]
