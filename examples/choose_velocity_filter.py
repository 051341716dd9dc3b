"""Chooses the velocity filter's cut-off of the hardware scenario from the sensor alone.

The authors' real-time program estimates velocity by backward difference through a
second-order Butterworth low-pass; its cut-off was never published. A
cut-off too low delays the estimate (a lag of about ``sqrt(2) / (2 pi f_c)`` seconds), one too
high passes the differentiated encoder and noise steps. This script picks it the way a sensor
engineer would, without looking at any controller: it runs the scenario's own sensor chain
(``make_sensors``: noise, encoder counts, backward difference, filter) on the desired
trajectory, as if the arm tracked it exactly, and reports the RMS error of the velocity
estimate against ``q_d'`` over the steady state for each cut-off, averaged over noise seeds.
The lowest is the cut-off to ship in ``models/paper-experiment-hardware.yaml``.

    python examples/choose_velocity_filter.py [--scenario paper-experiment-hardware]
"""

from __future__ import annotations

import argparse
import copy

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from satrise_drake.assembly import load_scenario
from satrise_drake.assembly.experiment import make_sensors
from satrise_drake.runs.metrics import rms, steady_state_mask
from satrise_drake.systems import DesiredTrajectory


def velocity_error(scenario, cutoff_hz: float, seed: int) -> float:
    """RMS of ``v_hat - q_d'`` [rad/s] over ``t >= steady_state_from_s``, both joints."""
    scenario = copy.deepcopy(scenario)
    scenario.sensors["velocity_estimate"].filter_cutoff_hz = cutoff_hz
    scenario.sensors["position_noise"].seed = seed
    n = scenario.num_joints
    builder = DiagramBuilder()
    trajectory = builder.AddSystem(DesiredTrajectory(scenario.trajectory))
    signal = trajectory.get_desired_state_output_port()
    for sensor in make_sensors(scenario):
        builder.AddSystem(sensor)
        builder.Connect(signal, sensor.get_input_port(0))
        signal = sensor.get_output_port(0)
    period = scenario.control_period_s
    measured = LogVectorOutput(signal, builder, period)  # read where a controller reads it
    truth = LogVectorOutput(trajectory.get_desired_state_output_port(), builder, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(scenario.duration_s)
    context = simulator.get_context()
    t = measured.FindLog(context).sample_times()
    error = (measured.FindLog(context).data()[n:] - truth.FindLog(context).data()[n:]).T
    return float(rms(error[steady_state_mask(t, scenario.steady_state_from_s)], axis=None))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper-experiment-hardware")
    parser.add_argument("--cutoffs-hz", type=float, nargs="+",
                        default=[50, 75, 100, 125, 150, 160, 170, 180, 190, 200, 250, 300])
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    sensors = scenario.sensors
    if not {"velocity_estimate", "position_noise", "encoder"} <= set(sensors):
        raise SystemExit(f"scenario {args.scenario!r} has no sampled velocity estimate from "
                         "noisy encoder counts")
    print(f"{args.scenario}: {scenario.control_period_s * 1e3:g} ms, "
          f"{sensors['encoder'].counts_per_rev:g} counts/rev, position noise "
          f"{sensors['position_noise'].std_rad:g} rad; RMS velocity error [rad/s]:")
    errors = {}
    for cutoff in args.cutoffs_hz:
        errors[cutoff] = float(np.mean([velocity_error(scenario, cutoff, seed)
                                        for seed in range(1, args.seeds + 1)]))
        print(f"  {cutoff:6.1f} Hz  {errors[cutoff]:.5f}")
    best = min(errors, key=errors.get)
    print(f"lowest: {best:g} Hz ({errors[best]:.5f} rad/s)")


if __name__ == "__main__":
    main()
