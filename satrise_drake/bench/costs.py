"""Per-evaluation costs: the whole closed loop's derivative against the MultibodyPlant's alone,
and one controller evaluation. Each is the best of a few repeats (the machine is shared)."""

from __future__ import annotations

import copy
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Saturation

from satrise_drake.assembly.experiment import build_experiment, make_controller
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.systems.friction import JointFriction
from satrise_drake.systems.inertia_shaping import InertiaShaping
from satrise_drake.systems.trajectory import DesiredTrajectory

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
    rng = np.random.default_rng(0)
    plant = scenario.load_arm()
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


def _loop_step(scenario: Scenario, *, law=True, friction=True, trajectory=True, shaping=True,
               samples: int = 2000):
    """One derivative evaluation (a callable of the sample index) of the paper loop with the
    parts not wanted replaced by constant C++ sources: what each part costs is the
    difference (``loop_breakdown_us``)."""
    builder = DiagramBuilder()
    plant = scenario.load_arm(builder)
    n = plant.num_velocities()
    state = plant.get_state_output_port()
    desired = (builder.AddSystem(DesiredTrajectory(scenario.trajectory)).get_output_port(0)
               if trajectory else builder.AddSystem(ConstantVectorSource(np.zeros(2 * n)))
               .get_output_port())
    if law:
        controller = builder.AddSystem(make_controller(scenario))
        builder.Connect(state, controller.get_estimated_state_input_port())
        builder.Connect(desired, controller.get_desired_state_input_port())
        control = controller.get_control_output_port()
    else:
        control = builder.AddSystem(ConstantVectorSource(np.ones(n))).get_output_port()
    if shaping:
        shaper = builder.AddSystem(InertiaShaping(plant))
        builder.Connect(state, shaper.get_estimated_state_input_port())
        builder.Connect(control, shaper.get_control_input_port())
        control = shaper.get_generalized_force_output_port()
    limits = np.asarray(scenario.torque_limits_nm, dtype=float)
    saturation = builder.AddSystem(Saturation(-limits, limits))
    builder.Connect(control, saturation.get_input_port())
    builder.Connect(saturation.get_output_port(), plant.get_actuation_input_port())
    if friction:
        joint_friction = builder.AddSystem(JointFriction(scenario.friction))
        builder.Connect(state, joint_friction.get_state_input_port())
        force = joint_friction.get_generalized_force_output_port()
    else:
        force = builder.AddSystem(ConstantVectorSource(np.zeros(n))).get_output_port()
    builder.Connect(force, plant.get_applied_generalized_force_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    derivatives = diagram.AllocateTimeDerivatives()
    rng = np.random.default_rng(1)
    times = rng.uniform(0.0, scenario.duration_s, samples)
    states = rng.uniform(-0.95, 0.95, (samples, context.num_continuous_states()))

    def step(k):
        context.SetTimeAndContinuousState(times[k], states[k])
        diagram.CalcTimeDerivatives(context, derivatives)
    return step


def loop_breakdown_us(scenario: Scenario, *, samples: int = 2000) -> dict:
    """What each part of the closed loop adds to one derivative evaluation [us]: the loop's
    cost with and without it (replaced by a constant C++ source), measured in turns."""
    parts = ("law", "friction", "trajectory", "shaping")
    steps = [_loop_step(scenario, samples=samples)]
    steps += [_loop_step(scenario, samples=samples, **{part: False}) for part in parts]
    steps.append(_loop_step(scenario, samples=samples, **{part: False for part in parts}))
    full, *without, bare = _best_us(steps, samples)
    out = {"loop_us": full, "plant_and_saturation_us": bare}
    out.update({f"{part}_us": full - cost for part, cost in zip(parts, without)})
    return out


def controller_cost_us(scenario: Scenario, *, samples: int = 2000,
                       sampled_period_s: float = 1e-3) -> dict:
    """Microseconds per controller evaluation, the saturated RISE law alone with fixed
    inputs.

    Sampled: one sample (trapezoidal update, sign, held control) in a Simulator of the
    controller alone. Continuous: one derivative and one control evaluation after an input
    change (so nothing is served from the cache)."""

    sampled_scenario = copy.deepcopy(scenario)
    sampled_scenario.control_period_s = sampled_period_s
    sampled = make_controller(sampled_scenario)
    context = sampled.CreateDefaultContext()
    n = sampled.num_joints
    x = np.resize(np.array([0.1, -0.2, 0.5, 0.3]), 2 * n)
    sampled.get_estimated_state_input_port().FixValue(context, x)
    sampled.get_desired_state_input_port().FixValue(context, x + 0.01)
    simulator = Simulator(sampled, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(samples * sampled.period)
    per_sample = (time.perf_counter() - start) / samples * 1e6

    continuous_scenario = copy.deepcopy(scenario)
    continuous_scenario.control_period_s = 0.0
    continuous = make_controller(continuous_scenario)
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
