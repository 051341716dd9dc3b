"""Searches the fair gains of the two baselines on the paper scenario (section VI).

"Each controller was tuned to achieve the best possible performance, given the saturation
bounds." On hardware, noise, sampling and unmodelled dynamics bound how fast a loop may be;
an ideal simulation has no such bound, and there any baseline gets better with more gain
without end. So the comparison is made at equal loop speed: each joint's linearised closed
loop may be no faster than the saturated RISE law's with the paper's gains (the largest
|pole| of ``linearized_error_poles``: 45.3 and 26.8 rad/s), the loop speed that the paper's
hardware demonstrably tolerated. Within that, the script minimises the steady-state RMS
tracking error, summed over the joints, of the paper scenario (same initial condition,
friction and torque limits as the saturated RISE run), by a deterministic compass search
in log-space:

- PID, per joint: ``m s^3 + kd s^2 + kp s + ki = m (s + w1)(s^2 + 2 zeta w2 s + w2^2)``,
  searched over ``w1, w2 <= w_max`` and ``0.2 <= zeta <= 1``;
- adaptive, per joint: the feedback's slope near zero, ``kp lambda_p`` and ``kv lambda_v``,
  gives ``m s^2 + kv lambda_v s + kp lambda_p`` with natural frequency ``<= w_max`` and
  ``0.2 <= zeta <= 1``; also the split of the bounded amplitude between kp and kv (their sum
  is what the a-priori bound leaves under the torque limit), alpha and the adaptation rates;

with ``m_i`` the arm's effective inertia of joint i (its smallest ``1/(M^-1)_ii``). Every
candidate must stay finite and inside the torque limits. ``--speed hardware`` instead allows
``w_max = 500 rad/s`` (half of 1/T at the hardware's 1 kHz), to show what an ideal
simulation gives a baseline that is limited only by the sampling rate.

It prints the best gains as a YAML block for the scenario's file.

    python examples/tune_baselines.py --controller pid-antiwindup [--scenario NAME] [--evaluations 60]
"""

import argparse
import math

import numpy as np

from satrise_drake.assembly import load_scenario
from satrise_drake.runs import simulate
from satrise_drake.studies.gain_space import gain_space


def compass_search(f, x0, lower, upper, step, evaluations):
    """Deterministic pattern search: try +-step along each axis, halve when nothing helps."""
    x, fx = np.clip(x0, lower, upper), None
    fx = f(x)
    history = [(x.copy(), fx)]
    while len(history) < evaluations and step > 1e-2:
        improved = False
        for i in range(len(x)):
            for sign in (1, -1):
                trial = x.copy()
                trial[i] = np.clip(trial[i] + sign * step, lower[i], upper[i])
                if trial[i] == x[i] or len(history) >= evaluations:
                    continue
                ft = f(trial)
                history.append((trial, ft))
                if ft < fx:
                    x, fx, improved = trial, ft, True
                    break
        if not improved:
            step /= 2
    return x, fx, history


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", required=True, choices=["pid-antiwindup", "adaptive-bounded"])
    parser.add_argument("--speed", choices=["rise", "hardware"], default="rise",
                        help="loop-speed bound: the saturated RISE law's (default) or 1 kHz's")
    parser.add_argument("--scenario", default="paper-experiment",
                        help="shipped scenario name or YAML file to tune on")
    parser.add_argument("--evaluations", type=int, default=60)
    parser.add_argument("--duration", type=float, default=20.0,
                        help="simulated time per candidate [s]; steady state from 10 s")
    args = parser.parse_args(argv)

    scenario = load_scenario(args.scenario)
    space = gain_space(scenario, args.controller, args.speed)
    print(f"effective inertias {np.round(space.inertia, 4)} kg m^2; loop speed at most "
          f"{np.round(space.w_max, 2)} rad/s")
    if space.available is not None:
        print(f"feedback amplitude under the a-priori bound {np.round(space.available, 2)} N m")
    lower, upper, x0, field = space.lower, space.upper, space.start, space.field
    make = space.gains

    def objective(x):
        setattr(scenario, field, make(x))
        try:
            run = simulate(scenario, args.controller, duration_s=args.duration)
        except ValueError as error:
            print(f"  refused: {error}")
            return math.inf
        s = run.summary
        value = sum(s.rms_error_deg) if s.all_finite else math.inf
        print(f"  rms error {np.round(s.rms_error_deg, 4)} deg, max torque "
              f"{np.round(s.max_abs_torque_nm, 1)} -> {value:.5f}", flush=True)
        return value

    x, fx, history = compass_search(objective, x0, lower, upper, step=1.0,
                                    evaluations=args.evaluations)
    gains = make(x)
    print(f"\nbest of {len(history)} candidates: summed steady-state RMS error {fx:.5f} deg")
    print(f"coordinates at the box's upper face: {[i for i in range(len(x)) if x[i] >= upper[i] - 1e-9]}")
    print(f"{field}:")
    for name, value in vars(gains).items():
        if value:
            print(f"  {name}: [{', '.join(f'{v:.6g}' for v in value)}]")


if __name__ == "__main__":
    main()
