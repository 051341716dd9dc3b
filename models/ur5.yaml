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
controllers:
  saturated-rise:
    gains:
      alpha1: [4.477, 2.008, 8.341, 6.072, 5.921, 12.49]
      alpha2: [10.12, 4.538, 18.95, 13.8, 13.46, 28.34]
      alpha3: [57.35, 25.72, 107.4, 78.23, 76.3, 160.6]
      gamma1: [24.12, 10.86, 44.6, 32.42, 31.62, 66.83]
      gamma2: [3.076, 1.409, 5.589, 4.064, 3.963, 8.376]
      beta: [1.15, 0.8203, 0.2052, 0.5829, 1.773, 6.198]
