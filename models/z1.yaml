# The Unitree Z1 arm, from example-robot-data's description as published
# (z1_description/urdf/z1.urdf; see panda.yaml for where the files are): 6 joints (joint1,
# joint2, joint3, joint4, joint5, joint6), effort limits 30, 60, 30, 30, 30, 30 N m and joint
# damping 1, 2, 1, 1, 1, 1 N m s/rad from the description (the plant keeps the damping); the 1
# joints that are not the arm's locked at 0.
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully), 30 and 20 deg in turn (at most a
# quarter of the range), 1 rad/s (at most half the speed limit); gravity and damping
# feedforward from the model; no friction added.
name: z1
model: package://example-robot-data/robots/z1_description/urdf/z1.urdf
model_options:
  locked_joints: {jointGripper: 0.0}
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
damping_feedforward: true
trajectory:
  home_deg: [0.0, 85.0, -82.5, 0.0, 0.0, 0.0]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

