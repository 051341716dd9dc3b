# The Universal Robots UR3, from example-robot-data's description as published
# (ur_description/urdf/ur3_robot.urdf; see panda.yaml for where the files are): 6 joints
# (shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
# wrist_3_joint), effort limits 330, 330, 150, 54, 54, 54 N m and joint damping 0, 0, 0, 0, 0,
# 0 N m s/rad from the description (the plant keeps the damping).
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully), 30 and 20 deg in turn (at most a
# quarter of the range), 1 rad/s (at most half the speed limit); gravity feedforward from the
# model; no friction added.
name: ur3
model: package://example-robot-data/robots/ur_description/urdf/ur3_robot.urdf
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
trajectory:
  home_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

