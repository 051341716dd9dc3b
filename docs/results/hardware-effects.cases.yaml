# The hardware's effects one at a time (docs, "The loop as it ran on hardware"):
#   satrise-drake robustness --cases docs/results/hardware-effects.cases.yaml \
#       --out docs/results/hardware-effects
# Each case is the paper-experiment-hardware scenario with parts of its sensor chain removed
# or its velocity filter moved; every controller runs every case.
base: paper-experiment-hardware
duration_s: 20.0
cases:
  - name: hardware
    overrides: {}
  - name: sampling-only
    # 1 kHz sampling and the hold, exact positions and velocities
    overrides:
      sensors: {encoder: null, position_noise: null, velocity_estimate: null}
  - name: counts-noise-no-filter
    # encoder counts and noise, velocity by backward difference without a filter
    overrides:
      sensors:
        velocity_estimate: {filter_cutoff_hz: 0.0}
  - name: counts-no-filter
    # encoder counts without noise, backward difference without a filter
    overrides:
      sensors:
        velocity_estimate: {filter_cutoff_hz: 0.0}
        position_noise: null
  - name: filter-100-hz
    overrides:
      sensors:
        velocity_estimate: {filter_cutoff_hz: 100.0}
  - name: filter-150-hz
    overrides:
      sensors:
        velocity_estimate: {filter_cutoff_hz: 150.0}
  - name: filter-200-hz
    overrides:
      sensors:
        velocity_estimate: {filter_cutoff_hz: 200.0}
