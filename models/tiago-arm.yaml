# The arm of PAL Robotics' TIAGo, from example-robot-data's description as published
# (tiago_description/robots/tiago_no_hand.urdf; see panda.yaml for where the files are): 7
# joints (arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint,
# arm_7_joint), effort limits 39, 39, 17.86, 17.86, 3, 6.6, 6.6 N m and joint damping 1, 1, 1,
# 1, 1, 1, 1 N m s/rad from the description (the plant keeps the damping); the 5 joints that
# are not the arm's locked at 0.
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully); moved, joint by joint, to where
# gravity asks least of the effort limits, since at the middle it asks more than half of one,
# 30 and 20 deg in turn (at most a quarter of the range), 1 rad/s (at most half the speed
# limit); gravity and damping feedforward from the model; no friction added.
name: tiago-arm
model: package://example-robot-data/robots/tiago_description/robots/tiago_no_hand.urdf
model_options:
  locked_joints: {wheel_right_joint: 0.0, wheel_left_joint: 0.0, torso_lift_joint: 0.0, head_1_joint: 0.0,
    head_2_joint: 0.0}
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
damping_feedforward: true
trajectory:
  home_deg: [62.7, -67.6, 1.6, 52.4, -44.7, 60.5, 89.5]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0, 30.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

