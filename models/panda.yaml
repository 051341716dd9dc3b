# The Franka Emika Panda of the example-robot-data package (pip install example-robot-data;
# its files install under site-packages/cmeel.prefix/share/example-robot-data/robots), loaded
# from its own URDF as published: 7 revolute joints, effort limits 87 x4 and 12 x3 N m from
# the URDF, its fingers locked, its base (panda_link0, the root link) welded to the world,
# gravity on (-z), the collision meshes left out (an arm in free space needs none).
#
# The trajectory is a ramped sine about the Panda's "ready" pose (inside every joint's
# limits: joint 4 must stay below -4 deg), so the arm starts at rest on it. The saturated
# RISE gains are what `satrise-drake design --scenario panda` proposes for it (a test checks
# they still are), with gravity feedforward from the same model; the PID's come from its
# fair rule. The friction is illustrative (Coulomb and viscous, of the order a harmonic
# drive shows), not an identification of the Panda; the controller does not know it.
name: panda
model: package://example-robot-data/robots/panda_description/urdf/panda.urdf
model_options:
  locked_joints: {panda_finger_joint1: 0.0, panda_finger_joint2: 0.0}
duration_s: 10.0
steady_state_from_s: 5.0
gravity_feedforward: true
trajectory:
  home_deg: [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]
  offset_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  amplitude_deg: [30.0, 20.0, 30.0, 20.0, 30.0, 20.0, 30.0]
  frequency_rad_s: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  ramp_per_s3: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
friction:
  coulomb_nm: [0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2]
  viscous_nm_s_per_rad: [0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05]
controllers:
  saturated-rise:
    gains:
      alpha1: [3.798, 1.344, 2.146, 2.578, 7.454, 6.837, 12.49]
      alpha2: [8.592, 3.061, 4.881, 5.85, 16.94, 15.54, 28.34]
      alpha3: [48.69, 17.34, 27.66, 33.15, 95.97, 88.06, 160.6]
      gamma1: [20.43, 7.241, 11.5, 13.83, 39.83, 36.53, 66.83]
      gamma2: [2.606, 0.9395, 1.466, 1.764, 4.993, 4.578, 8.376]
      beta: [1.909, 3.867, 1.038, 0.6813, 1.907, 3.568, 10.78]
