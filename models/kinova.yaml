# The Kinova Jaco 2 arm (j2s6s200, six joints), from example-robot-data's description as
# published (kinova_description/robots/kinova.urdf; see panda.yaml for where the files are): 6
# joints (j2s6s200_joint_1, j2s6s200_joint_2, j2s6s200_joint_3, j2s6s200_joint_4,
# j2s6s200_joint_5, j2s6s200_joint_6), effort limits 40, 80, 40, 20, 20, 20 N m and joint
# damping 0, 0, 0, 0, 0, 0 N m s/rad from the description (the plant keeps the damping).
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully), 30 and 20 deg in turn (at most a
# quarter of the range), 1 rad/s (at most half the speed limit); gravity feedforward from the
# model; no friction added.
name: kinova
model: package://example-robot-data/robots/kinova_description/robots/kinova.urdf
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
trajectory:
  home_deg: [0.0, 180.0, 180.0, 0.0, 180.0, 0.0]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0]
  frequency_rad_s: [0.6, 0.9, 0.6, 1.0, 0.8, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

