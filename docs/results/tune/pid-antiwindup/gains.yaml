# satrise-drake tune: best of 49 trials: summed steady-state RMS error 0.13836 deg
pid-antiwindup:
  kd: [130.21176051497855, 6.493939371883116]
  ki: [88930.41021523769, 1559.2181763010897]
  kp: [5894.010165611864, 174.28828105558992]
