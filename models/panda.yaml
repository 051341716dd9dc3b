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
      alpha1: [4.048, 1.432, 2.287, 2.747, 7.947, 7.29, 12.49]
      alpha2: [9.156, 3.257, 5.198, 6.232, 18.05, 16.56, 28.34]
      alpha3: [51.88, 18.46, 29.45, 35.31, 102.3, 93.86, 160.6]
      gamma1: [21.79, 7.722, 12.26, 14.75, 42.48, 38.95, 66.83]
      gamma2: [2.779, 1.002, 1.564, 1.881, 5.324, 4.882, 8.376]
      beta: [1.767, 3.54, 0.9657, 0.6317, 1.776, 3.322, 10.78]
