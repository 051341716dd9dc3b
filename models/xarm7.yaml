# The UFACTORY xArm 7, from example-robot-data's description as published
# (xarm_description/urdf/xarm7.urdf; see panda.yaml for where the files are): 7 joints
# (joint1, joint2, joint3, joint4, joint5, joint6, joint7), effort limits 50, 50, 30, 30, 30,
# 20, 20 N m and joint damping 10, 10, 5, 5, 5, 2, 2 N m s/rad from the description (the plant
# keeps the damping).
#
# A zoo arm (docs/your-robot.md, "The zoo"; `satrise-drake zoo` designs and runs it): no gains
# here, `satrise-drake design` proposes them from the arm. The trajectory: a ramped sine about
# the middle of each joint's range (0 where it turns fully), 30 and 20 deg in turn (at most a
# quarter of the range), 1 rad/s (at most half the speed limit); gravity and damping
# feedforward from the model; no friction added.
name: xarm7
model: package://example-robot-data/robots/xarm_description/urdf/xarm7.urdf
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
damping_feedforward: true
trajectory:
  home_deg: [0.0, 1.0, 0.0, 107.0, 0.0, 41.5, 0.0]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0, 30.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
simulation: {switch_resolution_s: 0.0005}
controllers:
  saturated-rise: {}

