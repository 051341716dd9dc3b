# The left arm of PAL Robotics' TALOS humanoid, from example-robot-data's description as
# published (talos_data/robots/talos_reduced.urdf; see panda.yaml for where the files are): 7
# joints (arm_left_1_joint, arm_left_2_joint, arm_left_3_joint, arm_left_4_joint,
# arm_left_5_joint, arm_left_6_joint, arm_left_7_joint), effort limits 44.64, 22.32, 17.86,
# 17.86, 3, 6.6, 6.6 N m and joint damping 1, 1, 1, 1, 1, 1, 1 N m s/rad from the description
# (the plant keeps the damping); the 25 joints that are not the arm's locked at 0.
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully); moved, joint by joint, to where
# gravity asks least of the effort limits, since at the middle it asks more than half of one,
# 30 and 20 deg in turn (at most a quarter of the range), 1 rad/s (at most half the speed
# limit; slowed to 0.707 of that, in steps of sqrt 2, until the effort limits give what the
# design needs); gravity and damping feedforward from the model; no friction added.
name: talos-left-arm
model: package://example-robot-data/robots/talos_data/robots/talos_reduced.urdf
model_options:
  locked_joints: {torso_1_joint: 0.0, torso_2_joint: 0.0, head_1_joint: 0.0, head_2_joint: 0.0, arm_right_1_joint: 0.0,
    arm_right_2_joint: 0.0, arm_right_3_joint: 0.0, arm_right_4_joint: 0.0, arm_right_5_joint: 0.0,
    arm_right_6_joint: 0.0, arm_right_7_joint: 0.0, gripper_left_joint: 0.0, gripper_right_joint: 0.0,
    leg_left_1_joint: 0.0, leg_left_2_joint: 0.0, leg_left_3_joint: 0.0, leg_left_4_joint: 0.0, leg_left_5_joint: 0.0,
    leg_left_6_joint: 0.0, leg_right_1_joint: 0.0, leg_right_2_joint: 0.0, leg_right_3_joint: 0.0,
    leg_right_4_joint: 0.0, leg_right_5_joint: 0.0, leg_right_6_joint: 0.0}
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
damping_feedforward: true
trajectory:
  home_deg: [-49.7, 20.5, -91.2, -50.3, 19.1, -59.5, -0.7]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0, 20.0]
  frequency_rad_s: [0.707, 0.707, 0.707, 0.707, 0.707, 0.707, 0.707]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

