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

from satrise_drake.assembly import load_arm, load_scenario
from satrise_drake.runs import simulate
from satrise_drake.systems import AdaptiveGains, PidGains, linearized_error_poles
from satrise_drake.systems.adaptive_bounded import regressor_bound
from satrise_drake.systems.trajectory import DesiredTrajectory

HARDWARE_SPEED_RAD_S = 500.0  # 0.5 / T at the hardware's 1 kHz


def effective_inertia(scenario) -> np.ndarray:
    """``min_q 1 / (M^-1)_ii``: the inertia joint i feels with the other joint free."""
    plant = load_arm(scenario.model)
    context = plant.CreateDefaultContext()
    worst = np.full(2, np.inf)
    for q2 in np.linspace(-np.pi, np.pi, 73):
        plant.SetPositions(context, [0.0, q2])
        worst = np.minimum(worst, 1.0 / np.diag(np.linalg.inv(plant.CalcMassMatrix(context))))
    return worst


def pid_from(x, m, w_max):
    """x = log of (w1 / w_max, w2 / w_max, zeta), each per joint."""
    w1, w2, zeta = w_max * np.exp(x[0:2]), w_max * np.exp(x[2:4]), np.exp(x[4:6])
    return PidGains(kd=list(m * (w1 + 2 * zeta * w2)), kp=list(m * (2 * zeta * w1 * w2 + w2 ** 2)),
                    ki=list(m * w1 * w2 ** 2))


def pid_box():
    return np.log([0.02] * 4 + [0.2] * 2), np.zeros(6)


def adaptive_from(x, m, w_max, available):
    """x = log of (w_n / w_max, zeta) per joint, logit of the kp share per joint, log alpha,
    log of the adaptation-rate scale."""
    w, zeta = w_max * np.exp(x[0:2]), np.exp(x[2:4])
    share = 1.0 / (1.0 + np.exp(-x[4:6]))
    kp, kv = share * available, (1.0 - share) * available
    stiffness, damping = m * w ** 2, 2 * zeta * w * m
    base = AdaptiveGains()
    return AdaptiveGains(kp=list(kp), kv=list(kv), lambda_p=list(stiffness / kp),
                         lambda_v=list(damping / kv), alpha=[math.exp(x[6])] * 2,
                         gamma=list(np.asarray(base.gamma) * math.exp(x[7])),
                         theta_lower=base.theta_lower, theta_upper=base.theta_upper)


def adaptive_box():
    lower = np.concatenate([np.log([0.02] * 2 + [0.2] * 2), [-3.0, -3.0], [np.log(0.1), np.log(1e-3)]])
    upper = np.concatenate([np.zeros(4), [3.0, 3.0], [np.log(100.0), np.log(1e3)]])
    return lower, upper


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
    m = effective_inertia(scenario)
    if args.speed == "rise":
        w_max = np.array([np.abs(p).max() for p in linearized_error_poles(scenario.saturated_rise.gains)])
    else:
        w_max = np.full(2, HARDWARE_SPEED_RAD_S)
    print(f"effective inertias {np.round(m, 4)} kg m^2; loop speed at most {np.round(w_max, 2)} rad/s")
    if args.controller == "pid-antiwindup":
        lower, upper = pid_box()
        make = lambda x: pid_from(x, m, w_max)
        x0 = np.log([0.5, 0.5, 0.5, 0.5, 0.7, 0.7])
        field = "pid_antiwindup"
    else:
        bounds = DesiredTrajectory(scenario.trajectory).derivative_bounds(scenario.duration_s)
        box = AdaptiveGains()
        theta_max = np.maximum(np.abs(box.theta_lower), np.abs(box.theta_upper))
        feedforward = regressor_bound(bounds[1], bounds[2]) @ theta_max
        available = 0.999 * (np.asarray(scenario.torque_limits_nm) - feedforward)
        print(f"feedforward bound {np.round(feedforward, 2)} N m; feedback amplitude {np.round(available, 2)}")
        lower, upper = adaptive_box()
        make = lambda x: adaptive_from(x, m, w_max, available)
        x0 = np.concatenate([np.log([0.5, 0.5, 0.7, 0.7]), [0.0, 0.0], [np.log(5.0), 0.0]])
        field = "adaptive_bounded"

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
