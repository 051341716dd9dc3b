# satrise-drake design --scenario paper-experiment: saturated RISE gains for a phase margin of 25 deg within the torque limits,
# the baselines' from their fair rules (see design.md).
pid-antiwindup:
  kd: [249.91303517297578, 25.223714969358216]
  ki: [628733.1951156444, 91371.20456964996]
  kp: [21711.42241577139, 2629.4797320792027]
saturated-rise:
  gains:
    alpha1: [10.45, 12.49]
    alpha2: [26.65, 30.45]
    alpha3: [151.0, 172.6]
    beta: [5.554, 0.5061]
    gamma1: [47.62, 60.42]
    gamma2: [4.524, 6.368]
