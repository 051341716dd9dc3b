"""Property-based tests over random states, desired states and gains (hypothesis)."""

import numpy as np
import pytest
from helpers import fixed
from hypothesis import given, settings
from hypothesis import strategies as st

from satrise_drake.assembly import load_scenario
from satrise_drake.runs import simulate
from satrise_drake.systems import (
    AdaptiveGains,
    DesiredTrajectory,
    PidAntiWindupController,
    PidGains,
    SaturatedRiseController,
    SaturatedRiseGains,
    StateProjection,
)
from satrise_drake.systems.adaptive_bounded import AdaptiveBoundedTorqueController

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
vectors = st.lists(finite, min_size=4, max_size=4).map(np.array)
positive = st.floats(1e-3, 1e3, allow_nan=False)
gains = st.builds(lambda *v: SaturatedRiseGains(*[[a, b] for a, b in zip(v[::2], v[1::2])]),
                  *[positive] * 12)
projections = st.sampled_from([StateProjection("tanh"), StateProjection("tanh", 2.0, 3.0),
                               StateProjection("raw", 2.0, 3.0)])


@settings(max_examples=200, deadline=None)
@given(g=gains, projection=projections, x=vectors, xd=vectors, state=vectors)
def test_rise_output_within_gamma1_and_derivative_finite(g, projection, x, xd, state):
    controller = SaturatedRiseController(g, projection=projection, sign_mode="plain")
    context = fixed(controller, x, xd)
    context.SetContinuousState(state)            # any state, even far outside the box
    u = controller.get_control_output_port().Eval(context)
    assert np.all(np.abs(u) <= np.array(g.gamma1))
    assert np.all(np.isfinite(controller.EvalTimeDerivatives(context).CopyToVector()))
    assert np.all(np.isfinite(controller.get_signals_output_port().Eval(context)))


@settings(max_examples=100, deadline=None)
@given(x=vectors, xd=vectors, z=st.lists(finite, min_size=2, max_size=2),
       kp=positive, ki=positive, kd=positive)
def test_pid_update_finite_and_output_within_limits(x, xd, z, kp, ki, kd):
    pid = PidAntiWindupController(PidGains([kp, kp], [ki, ki], [kd, kd]), [60.0, 15.0])
    context = fixed(pid, x, xd)
    context.SetContinuousState(z)
    assert np.all(np.abs(pid.get_control_output_port().Eval(context)) <= [60.0, 15.0])
    assert np.all(np.isfinite(pid.EvalTimeDerivatives(context).CopyToVector()))


BOUNDS = DesiredTrajectory().derivative_bounds(30.0)


@settings(max_examples=100, deadline=None)
@given(x=vectors, xd=st.lists(st.floats(-2, 2), min_size=4, max_size=4).map(np.array),
       acc=st.lists(st.floats(-4, 4), min_size=2, max_size=2).map(np.array),
       theta=st.lists(finite, min_size=5, max_size=5).map(np.array))
def test_adaptive_update_finite_and_output_within_its_bound(x, xd, acc, theta):
    controller = AdaptiveBoundedTorqueController(AdaptiveGains(), [60.0, 15.0], BOUNDS[1], BOUNDS[2])
    context = fixed(controller, x, xd, acc)
    context.SetContinuousState(theta)
    tau = controller.get_control_output_port().Eval(context)
    assert np.all(np.abs(tau) <= controller.torque_bound + 1e-9)
    assert np.all(np.isfinite(controller.EvalTimeDerivatives(context).CopyToVector()))


@settings(max_examples=60, deadline=None)
@given(q=st.lists(st.floats(-10, 10), min_size=2, max_size=2).map(np.array),
       v=st.lists(st.floats(-1, 1), min_size=4, max_size=4).map(np.array),
       scale=st.floats(0.3, 1.0))
def test_the_loop_never_asks_more_torque_than_the_actuators_deliver(q, v, scale):
    """At any state of the loop (arm and filters), with actuators weaker than designed for,
    the torque the plant receives is within what they deliver, and M_hat(q) u is the
    model's mass matrix times the bounded law's u."""
    experiment, scale = _weak_loop(scale)
    loop = experiment.loop
    context = experiment.diagram.CreateDefaultContext()
    loop.plant.SetPositions(loop.plant.GetMyMutableContextFromRoot(context), q)
    loop.controller.set_law_state(loop.controller.GetMyMutableContextFromRoot(context), v)
    saturation = loop.saturation
    tau = saturation.get_output_port().Eval(saturation.GetMyContextFromRoot(context))
    limits = scale * np.array([60.0, 15.0])
    assert np.all(np.abs(tau) <= limits + 1e-12)
    u = loop.controller.get_control_output_port().Eval(
        loop.controller.GetMyContextFromRoot(context))
    m = loop.inertia_shaping.mass_matrix(q)
    np.testing.assert_allclose(tau, np.clip(m @ u, -limits, limits), rtol=1e-12, atol=1e-12)


_LOOPS = {}


def _weak_loop(scale):
    """The paper loop with actuators of ``scale`` times the limits (cached per scale step)."""
    from satrise_drake.assembly.experiment import build_experiment

    key = round(scale, 1)
    if key not in _LOOPS:
        scenario = load_scenario()
        scenario.actuator_limit_scale = key
        _LOOPS[key] = build_experiment(scenario)
    return _LOOPS[key], key


@settings(max_examples=4, deadline=None)
@given(offset=st.lists(st.floats(-40, 40), min_size=2, max_size=2),
       controller=st.sampled_from(["saturated-rise", "pid-antiwindup", "adaptive-bounded"]))
@pytest.mark.slow
def test_sampled_and_continuous_agree_as_the_period_shrinks(offset, controller):
    scenario = load_scenario()
    scenario.initial_position_deg = offset
    reference = simulate(scenario, controller, duration_s=0.4)
    errors = []
    for period in (2e-3, 2e-4):
        scenario.control_period_s = period
        run = simulate(scenario, controller, duration_s=0.4)
        errors.append(np.max(np.abs(run["q"] - reference["q"])))
    assert errors[1] <= errors[0] + 1e-6 and np.degrees(errors[1]) < 0.2, errors
