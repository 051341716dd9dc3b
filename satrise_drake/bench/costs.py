"""Per-evaluation costs: the whole closed loop's derivative against the MultibodyPlant's alone,
and one controller evaluation. Each is the best of a few repeats (the machine is shared)."""

from __future__ import annotations

import time

import numpy as np

from satrise_drake.assembly.arm import load_arm
from satrise_drake.assembly.scenario import Scenario

REPEATS = 7


def _best_us(steps, count: int, repeats: int = REPEATS) -> list[float]:
    """Microseconds per call of each ``step(k)`` of ``steps``, k = 0..count-1, the best of
    ``repeats`` passes; the steps take turns, so that a slower spell of the shared machine
    falls on all of them alike."""
    best = [np.inf] * len(steps)
    for step in steps:
        step(0)
    for _ in range(repeats):
        for i, step in enumerate(steps):
            start = time.perf_counter()
            for k in range(count):
                step(k)
            best[i] = min(best[i], (time.perf_counter() - start) / count)
    return [b * 1e6 for b in best]


def loop_derivative_cost_us(scenario: Scenario, *, samples: int = 2000) -> dict:
    """One derivative evaluation of the scenario's closed loop (saturated RISE, continuous)
    and one of its ``MultibodyPlant`` alone, at random states and times.

    Both are timed alike: set the time and state (so no cache entry survives), then
    ``CalcTimeDerivatives``. The plant alone has its actuation and applied-force inputs
    fixed; the loop evaluates everything that feeds them (trajectory, law, inertia shaping,
    saturation, friction)."""
    from satrise_drake.runs.simulate import build_experiment

    rng = np.random.default_rng(0)
    plant = load_arm(scenario.model)
    n = plant.num_velocities()
    plant_context = plant.CreateDefaultContext()
    plant.get_actuation_input_port().FixValue(plant_context, rng.uniform(-5, 5, n))
    plant.get_applied_generalized_force_input_port().FixValue(plant_context, rng.uniform(-1, 1, n))
    plant_derivatives = plant.AllocateTimeDerivatives()
    times = rng.uniform(0.0, scenario.duration_s, samples)
    states = np.hstack([rng.uniform(-4, 4, (samples, n)), rng.uniform(-3, 3, (samples, n))])

    def plant_step(k):
        plant_context.SetTimeAndContinuousState(times[k], states[k])
        plant.CalcTimeDerivatives(plant_context, plant_derivatives)

    experiment = build_experiment(scenario)
    diagram, loop = experiment.diagram, experiment.loop
    context = diagram.CreateDefaultContext()
    derivatives = diagram.AllocateTimeDerivatives()
    # Random plant and law states, laid out as the diagram's continuous state.
    plant_sub = loop.plant.GetMyMutableContextFromRoot(context)
    law_sub = loop.controller.GetMyMutableContextFromRoot(context)
    m = loop.controller.num_continuous_states()
    full = []
    for k in range(samples):
        loop.plant.SetPositionsAndVelocities(plant_sub, states[k])
        loop.controller.set_law_state(law_sub, rng.uniform(-0.95, 0.95, m))
        full.append(context.get_continuous_state_vector().CopyToVector())

    def loop_step(k):
        context.SetTimeAndContinuousState(times[k], full[k])
        diagram.CalcTimeDerivatives(context, derivatives)

    plant_us, loop_us = _best_us([plant_step, loop_step], samples)
    return {"loop_us": loop_us, "plant_us": plant_us, "ratio": loop_us / plant_us}


def controller_cost_us(scenario: Scenario, *, samples: int = 2000,
                       sampled_period_s: float = 1e-3) -> dict:
    """Microseconds per controller evaluation, the saturated RISE law alone with fixed
    inputs.

    Sampled: one sample (trapezoidal update, sign, held control) in a Simulator of the
    controller alone. Continuous: one derivative and one control evaluation after an input
    change (so nothing is served from the cache)."""
    import copy

    from pydrake.systems.analysis import Simulator

    from satrise_drake.assembly.controllers import controller_spec

    sampled_scenario = copy.deepcopy(scenario)
    sampled_scenario.control_period_s = sampled_period_s
    sampled = controller_spec("saturated-rise").make(sampled_scenario)
    context = sampled.CreateDefaultContext()
    x = np.array([0.1, -0.2, 0.5, 0.3])
    sampled.get_estimated_state_input_port().FixValue(context, x)
    sampled.get_desired_state_input_port().FixValue(context, x + 0.01)
    simulator = Simulator(sampled, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(samples * sampled.period)
    per_sample = (time.perf_counter() - start) / samples * 1e6

    continuous_scenario = copy.deepcopy(scenario)
    continuous_scenario.control_period_s = 0.0
    continuous = controller_spec("saturated-rise").make(continuous_scenario)
    context = continuous.CreateDefaultContext()
    port = continuous.get_estimated_state_input_port()
    continuous.get_desired_state_input_port().FixValue(context, x + 0.01)
    derivatives = continuous.AllocateTimeDerivatives()
    control = continuous.get_control_output_port()

    def evaluate(k):
        port.FixValue(context, x + 1e-6 * k)
        continuous.CalcTimeDerivatives(context, derivatives)
        control.Eval(context)

    return {"sampled_us_per_sample": per_sample,
            "continuous_us_per_evaluation": _best_us([evaluate], samples, repeats=1)[0],
            "budget_us": sampled.period * 1e6}
