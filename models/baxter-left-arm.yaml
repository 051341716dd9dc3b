# The left arm of Rethink Robotics' Baxter, from example-robot-data's description as published
# (baxter_description/urdf/baxter.urdf; see panda.yaml for where the files are): 7 joints
# (left_s0, left_s1, left_e0, left_e1, left_w0, left_w1, left_w2), effort limits 50, 50, 50,
# 50, 15, 15, 15 N m and joint damping 0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7 N m s/rad from the
# description (the plant keeps the damping); the 12 joints that are not the arm's locked at 0.
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully); moved, joint by joint, to where
# gravity asks least of the effort limits, since at the middle it asks more than half of one,
# 30 and 20 deg in turn (at most a quarter of the range), 1 rad/s (at most half the speed
# limit); gravity and damping feedforward from the model; no friction added.
name: baxter-left-arm
model: package://example-robot-data/robots/baxter_description/urdf/baxter.urdf
model_options:
  locked_joints: {head_pan: 0.0, right_s0: 0.0, right_s1: 0.0, right_e0: 0.0, right_e1: 0.0, right_w0: 0.0,
    right_w1: 0.0, right_w2: 0.0, l_gripper_l_finger_joint: 0.0, l_gripper_r_finger_joint: 0.0, r_gripper_l_finger_joint: 0.0,
    r_gripper_r_finger_joint: 0.0}
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
damping_feedforward: true
trajectory:
  home_deg: [-60.3, -93.0, 101.1, 129.5, -9.7, 99.5, -4.8]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0, 30.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

