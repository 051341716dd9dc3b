"""Calibrates the simulated arm's friction against the torques the paper published.

Section VI names the friction model (Makkar et al. 2007) but never gives its values. What it
does publish is the saturated RISE run's steady-state RMS torque: 14.3363 and 1.1883 N m.
This script fixes the friction's *shape* from the published identification of the same
lab's two-link direct-drive testbed (viscous f_d = (5.3, 1.1) N m s/rad, static
f_s = (8.45, 2.35) N m; a Stribeck bump of 0.2 f_s with rates 5 and 1.25 s/rad; Coulomb
sharpness 5 s/rad, rates under which the friction's rate of change stays within what the
paper's condition (24) covers, docs/equations.md, "Friction") and finds one scale per joint so that the
closed loop reproduces the published RMS torques:

1. a first guess from inverse dynamics along q_d over the steady state
   (tau = M(q_d) q_d'' + C(q_d, q_d') q_d' + s F(q_d'), solved for s per joint);
2. the authority check (docs/equations.md, "The arm"): sup |q_d'' + M^-1 (C q_d' + F)| must stay
   below gamma1, or the joint cannot be held;
3. closed-loop refinement: simulate the paper scenario, s_i <- s_i * target_i / measured_i,
   until every RMS torque is within --tolerance.

It prints the friction block for ``models/paper-experiment.yaml``.

    python examples/calibrate_friction.py [--duration 30] [--tolerance 0.02]
"""

from __future__ import annotations

import argparse

import numpy as np

from satrise_drake.assembly import load_arm, load_scenario
from satrise_drake.runs import simulate
from satrise_drake.systems import DesiredTrajectory, FrictionParams, friction_torque

TARGET_RMS_TORQUE = np.array([14.3363, 1.1883])  # section VI, saturated RISE
TESTBED_VISCOUS = np.array([5.3, 1.1])
TESTBED_STATIC = np.array([8.45, 2.35])


def testbed_shape() -> FrictionParams:
    return FrictionParams(
        stribeck_nm=list(0.2 * TESTBED_STATIC),
        stribeck_fast_s_per_rad=[5.0, 5.0],
        stribeck_slow_s_per_rad=[1.25, 1.25],
        coulomb_nm=list(TESTBED_STATIC),
        coulomb_sharpness_s_per_rad=[5.0, 5.0],
        viscous_nm_s_per_rad=list(TESTBED_VISCOUS),
    )


def along_trajectory(scenario, friction: FrictionParams):
    """Inertial torque, friction torque and demanded acceleration u along q_d (t >= t_ss)."""
    plant = load_arm(scenario.model)
    context = plant.CreateDefaultContext()
    trajectory = DesiredTrajectory(scenario.trajectory)
    coefficients = friction.arrays()
    inertial, frictional, demand = [], [], []
    for t in np.arange(scenario.steady_state_from_s, scenario.duration_s, 1e-3):
        q, qd, qdd = trajectory.derivatives(t, 2)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, qd)
        m = plant.CalcMassMatrix(context)
        bias = plant.CalcBiasTerm(context)
        f = friction_torque(coefficients, qd)
        inertial.append(m @ qdd + bias)
        frictional.append(f)
        demand.append(qdd + np.linalg.solve(m, bias + f))
    return np.array(inertial), np.array(frictional), np.array(demand)


def inverse_dynamics_scale(scenario, shape: FrictionParams) -> np.ndarray:
    """Per-joint s with RMS(inertial + s F_shape) = target along q_d."""
    inertial, frictional, _ = along_trajectory(scenario, shape)
    a = np.mean(frictional ** 2, axis=0)
    b = 2 * np.mean(inertial * frictional, axis=0)
    c = np.mean(inertial ** 2, axis=0) - TARGET_RMS_TORQUE ** 2
    return (-b + np.sqrt(b ** 2 - 4 * a * c)) / (2 * a)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper-experiment")
    parser.add_argument("--duration", type=float, default=None, help="simulated time [s]")
    parser.add_argument("--tolerance", type=float, default=0.02, help="relative RMS torque error")
    parser.add_argument("--iterations", type=int, default=4)
    args = parser.parse_args(argv)

    scenario = load_scenario(args.scenario)
    if args.duration:
        scenario.duration_s = args.duration
    shape = testbed_shape()
    scale = inverse_dynamics_scale(scenario, shape)
    print(f"inverse-dynamics scale of the testbed friction: {np.round(scale, 4)}")
    gamma1 = np.asarray(scenario.controllers["saturated-rise"].gains.gamma1)
    for iteration in range(args.iterations + 1):
        friction = shape.scaled(scale)
        demand = np.max(np.abs(along_trajectory(scenario, friction)[2]), axis=0)
        print(f"  authority: sup|q_d'' + M^-1(C q_d' + F)| = {np.round(demand, 2)} rad/s^2 "
              f"against gamma1 = {gamma1}")
        if np.any(demand >= gamma1):
            print("  warning: a joint needs more acceleration than gamma1 allows")
        scenario.friction = friction
        run = simulate(scenario)
        measured = np.array(run.summary.rms_torque_nm)
        relative = measured / TARGET_RMS_TORQUE - 1
        print(f"iteration {iteration}: scale {np.round(scale, 4)} -> RMS torque "
              f"{np.round(measured, 3)} N m ({np.round(100 * relative, 1)} %), RMS error "
              f"{np.round(run.summary.rms_error_deg, 4)} deg, all_finite {run.summary.all_finite}")
        if np.all(np.abs(relative) <= args.tolerance) or iteration == args.iterations:
            break
        scale = scale * TARGET_RMS_TORQUE / measured
    a = friction.arrays()
    print("\nfriction:")
    for name, values in a.items():
        print(f"  {name}: [{', '.join(f'{v:.4g}' for v in values)}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
