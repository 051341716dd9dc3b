# The SO-100 arm (LeRobot), from example-robot-data's description as published
# (so_arm_description/urdf/so100.urdf; see panda.yaml for where the files are): 5 joints
# (shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll), effort limits 35, 35, 35,
# 35, 35 N m and joint damping 0, 0, 0, 0, 0 N m s/rad from the description (the plant keeps
# the damping); the 1 joints that are not the arm's locked at 0.
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully), 30 and 20 deg in turn (at most a
# quarter of the range), 1 rad/s (at most half the speed limit); gravity feedforward from the
# model; no friction added.
name: so100
model: package://example-robot-data/robots/so_arm_description/urdf/so100.urdf
model_options:
  locked_joints: {gripper: 0.0}
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
trajectory:
  home_deg: [0.0, 100.3, -90.0, -37.2, 0.0]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0]
  frequency_rad_s: [0.955, 1.0, 0.955, 1.0, 0.955]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

