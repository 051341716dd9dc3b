# The shipped robustness matrix: `satrise-drake robustness` runs every controller on each
# case. A case overrides fields of the base scenario (any field of a scenario file).
base: paper-experiment
duration_s: 20.0
cases:
  - name: nominal
    overrides: {}
  - name: disturbance
    # sinusoids on both joints and a 5 N m / 1 N m pulse on joint 1 / 2 in the steady state
    overrides:
      disturbance:
        sine_amplitude_nm: [3.0, 0.3]
        sine_frequency_rad_s: [5.0, 7.0]
        step_amplitude_nm: [5.0, 1.0]
        step_start_s: 12.0
        step_duration_s: 2.0
  - name: inertia-mismatch
    # the controllers believe the arm 20% heavier than it is
    overrides:
      controller_inertia_scale: 1.2
  - name: payload
    # 0.3 kg at the tip of link 2, picked up at t = 12 s
    overrides:
      payload:
        mass_kg: 0.3
        attach_time_s: 12.0
  - name: weak-actuators
    # the motors deliver 80% of the limits the controllers were designed for
    overrides:
      actuator_limit_scale: 0.8
  - name: sensor-fault
    # the encoders freeze for 50 ms in the steady state
    overrides:
      sensors:
        position_freeze:
          start_s: 14.0
          duration_s: 0.05
