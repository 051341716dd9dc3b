"""Property-based tests over random states, desired states and gains (hypothesis)."""

import numpy as np
import pytest
from helpers import fixed
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.primitives import Saturation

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


@settings(max_examples=100, deadline=None)
@given(value=st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=2).map(np.array))
def test_saturation_block_output_within_limits(value):
    saturation = Saturation(np.array([-60.0, -15.0]), np.array([60.0, 15.0]))
    context = saturation.CreateDefaultContext()
    saturation.get_input_port().FixValue(context, value)
    out = saturation.get_output_port().Eval(context)
    assert np.all(np.abs(out) <= [60.0, 15.0])
    np.testing.assert_array_equal(out, np.clip(value, [-60, -15], [60, 15]))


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
