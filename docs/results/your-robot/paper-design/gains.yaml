# satrise-drake design --scenario paper-experiment: saturated RISE gains for a phase margin of 25 deg within the torque limits,
# the baselines' from their fair rules (see design.md).
pid-antiwindup:
  kd: [212.83170365973638, 25.442465132517754]
  ki: [388336.8715964225, 93769.10349152003]
  kp: [15746.466077418028, 2675.285300350477]
saturated-rise:
  gains:
    alpha1: [8.792, 12.5]
    alpha2: [19.97, 28.37]
    alpha3: [113.2, 160.7]
    beta: [5.797, 0.4594]
    gamma1: [47.01, 66.89]
    gamma2: [5.892, 8.384]
