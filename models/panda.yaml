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
simulation:
  # Sign switches located to 0.5 ms (the default 0.1 ms isolates seven joints' switches
  # four times as finely, at a quarter of the speed: measured on the Panda, 0.12x against
  # 0.49x real time, steady-state errors 0.0003-0.0017 deg against 0.0003-0.008 deg).
  switch_resolution_s: 5.0e-4
controllers:
  saturated-rise:
    gains:
      alpha1: [4.217, 1.476, 2.358, 2.833, 8.447, 7.826, 12.5]
      alpha2: [9.809, 3.427, 5.472, 6.561, 20.03, 18.69, 29.27]
      alpha3: [55.59, 19.42, 31.01, 37.18, 113.5, 105.9, 165.9]
      gamma1: [21.8, 7.725, 12.26, 14.76, 42.5, 38.97, 64.28]
      gamma2: [2.595, 0.9516, 1.485, 1.787, 4.801, 4.327, 7.518]
      beta: [1.742, 3.471, 0.9589, 0.6258, 1.76, 3.281, 11.18]
