"""The two baselines alone: anti-windup freezing, projection, regressor, a-priori bound."""

import numpy as np
import pytest

from satrise_drake.assembly import load_arm, load_scenario
from satrise_drake.runs import simulate
from satrise_drake.systems import (
    AdaptiveBoundedTorqueController,
    AdaptiveGains,
    DesiredTrajectory,
    PidAntiWindupController,
    PidGains,
    planar_two_link_regressor,
)

LIMITS = np.array([60.0, 15.0])


def pid_context(pid, x, xd, z):
    context = pid.CreateDefaultContext()
    pid.get_estimated_state_input_port().FixValue(context, x)
    pid.get_desired_state_input_port().FixValue(context, xd)
    context.SetContinuousState(z)
    return context


def test_pid_law_and_clipping():
    pid = PidAntiWindupController(PidGains(kp=[100, 10], ki=[50, 5], kd=[10, 1]), LIMITS)
    x, xd, z = np.array([0.1, -0.2, 0.5, 0.0]), np.array([0.2, 0.1, 0.0, 1.0]), [0.3, -0.4]
    context = pid_context(pid, x, xd, z)
    e1, e1dot = xd[:2] - x[:2], xd[2:] - x[2:]
    tau_c = np.array([100, 10]) * e1 + np.array([50, 5]) * z + np.array([10, 1]) * e1dot
    np.testing.assert_allclose(pid.get_control_output_port().Eval(context), tau_c)
    np.testing.assert_allclose(pid.EvalTimeDerivatives(context).CopyToVector(), e1)
    context = pid_context(pid, x, xd + np.array([10, -10, 0, 0]), z)  # far off: saturated
    np.testing.assert_allclose(pid.get_control_output_port().Eval(context), [60.0, -15.0])


@pytest.mark.parametrize("e1, z, frozen", [
    # saturated positive, error positive -> frozen; error negative -> integrates
    ([1.0, 0.01], [0.0, 0.0], [True, False]),
    ([-1.0, -0.01], [0.0, 0.0], [True, False]),
    # saturated through the integral with an error of the other sign -> integrates
    ([-0.01, 0.01], [10.0, -10.0], [False, False]),
    # saturated through the integral with an error of the same sign -> frozen
    ([0.01, -0.01], [10.0, -10.0], [True, True]),
    # not saturated -> integrates whatever the sign
    ([0.01, -0.01], [0.0, 0.0], [False, False]),
])
def test_pid_integrator_freezes_exactly_when_saturated_and_same_sign(e1, z, frozen):
    pid = PidAntiWindupController(PidGains(kp=[100, 10], ki=[10, 2], kd=[0, 0]), LIMITS)
    context = pid_context(pid, np.zeros(4), np.concatenate([e1, [0, 0]]), z)
    derivative = pid.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_array_equal(derivative == 0.0, frozen)
    np.testing.assert_allclose(derivative[~np.array(frozen)], np.array(e1)[~np.array(frozen)])


def test_pid_validation():
    with pytest.raises(ValueError, match="PID gain 'kd' must be >= 0"):
        PidAntiWindupController(PidGains(kd=[-1.0, 0.0]), LIMITS)
    with pytest.raises(ValueError, match="torque_limits"):
        PidAntiWindupController(PidGains(), [60.0])


def test_regressor_matches_the_plant():
    plant = load_arm("two_link_arm.urdf")
    context = plant.CreateDefaultContext()
    theta = np.array([1.05, 0.09, 0.01, 4.0, 0.7])   # the URDF's p and some viscous friction
    for q, v, a in np.random.default_rng(3).normal(scale=2.0, size=(20, 3, 2)):
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        expected = (plant.CalcMassMatrix(context) @ a + plant.CalcBiasTerm(context)
                    + theta[3:] * v)
        np.testing.assert_allclose(planar_two_link_regressor(q, v, a) @ theta, expected,
                                   atol=1e-12)


def adaptive(gains=None, limits=LIMITS):
    bounds = DesiredTrajectory().derivative_bounds(30.0)
    return AdaptiveBoundedTorqueController(gains or AdaptiveGains(), limits, bounds[1], bounds[2])


@pytest.mark.slow
def test_adaptive_law_and_projection():
    controller = adaptive()
    context = controller.CreateDefaultContext()
    g = AdaptiveGains().arrays()
    x, xd, qdd = np.array([0.2, -0.1, 0.3, 0.4]), np.array([0.1, 0.2, -0.5, 0.6]), [1.0, -2.0]
    controller.get_estimated_state_input_port().FixValue(context, x)
    controller.get_desired_state_input_port().FixValue(context, xd)
    controller.get_desired_acceleration_input_port().FixValue(context, qdd)
    theta = 0.5 * (g["theta_lower"] + g["theta_upper"])
    y_d = planar_two_link_regressor(xd[:2], xd[2:], qdd)
    e1, e1dot = xd[:2] - x[:2], xd[2:] - x[2:]
    tau = y_d @ theta + g["kp"] * np.tanh(g["lambda_p"] * e1) + g["kv"] * np.tanh(g["lambda_v"] * e1dot)
    np.testing.assert_allclose(controller.get_control_output_port().Eval(context), tau)
    update = g["gamma"] * (y_d.T @ (e1dot + g["alpha"] * np.tanh(e1)))
    np.testing.assert_allclose(controller.EvalTimeDerivatives(context).CopyToVector(), update)
    # At the faces of the box the outward components are zeroed, the inward ones kept.
    at_faces = np.where(update > 0, g["theta_upper"], g["theta_lower"])
    context.SetContinuousState(at_faces)
    np.testing.assert_array_equal(controller.EvalTimeDerivatives(context).CopyToVector()[update != 0], 0.0)
    inward = np.where(update > 0, g["theta_lower"], g["theta_upper"])
    context.SetContinuousState(inward)
    np.testing.assert_allclose(controller.EvalTimeDerivatives(context).CopyToVector(), update)
    np.testing.assert_allclose(controller.get_theta_hat_output_port().Eval(context), inward)


@pytest.mark.slow
def test_adaptive_bound_is_computed_and_enforced():
    controller = adaptive()
    bounds = DesiredTrajectory().derivative_bounds(30.0)
    v, a = bounds[1], bounds[2]
    g = AdaptiveGains().arrays()
    theta_max = np.maximum(np.abs(g["theta_lower"]), np.abs(g["theta_upper"]))
    row1 = np.array([a[0], a[1], 2 * a[0] + a[1] + 2 * v[0] * v[1] + v[1] ** 2, v[0], 0])
    row2 = np.array([0, a[0] + a[1], a[0] + v[0] ** 2, 0, v[1]])
    expected = np.array([row1 @ theta_max, row2 @ theta_max]) + g["kp"] + g["kv"]
    np.testing.assert_allclose(controller.torque_bound, expected)
    with pytest.raises(ValueError, match=r"a-priori torque bound .* exceeds the limits"):
        adaptive(AdaptiveGains(kp=[50.0, 4.0]))
    with pytest.raises(ValueError, match="theta_lower <= theta_upper"):
        adaptive(AdaptiveGains(theta_lower=[2.0, 0.0, 0.0, 0.0, 0.0]))


@pytest.mark.slow
def test_adaptive_bound_holds_and_estimates_stay_in_the_box_along_a_run():
    scenario = load_scenario()
    run = simulate(scenario, "adaptive-bounded", duration_s=6.0)
    bound = adaptive(scenario.controllers["adaptive-bounded"]).torque_bound   # the scenario's tuned gains
    assert np.all(bound <= LIMITS)
    assert run.summary.all_finite
    assert np.all(np.abs(run["u"]) <= bound + 1e-9)          # commanded torque
    g = scenario.controllers["adaptive-bounded"].arrays()
    theta = run["theta_hat"]
    assert np.all(theta >= g["theta_lower"]) and np.all(theta <= g["theta_upper"])
    assert np.any(theta == g["theta_lower"]) or np.any(theta == g["theta_upper"])  # reached a face
    assert np.ptp(theta, axis=0).max() > 0  # the estimates do adapt


def test_pid_runs_in_the_loop():
    run = simulate(load_scenario(), "pid-antiwindup", duration_s=3.0)
    assert run.summary.all_finite and run.summary.sign_switch_events is None
    assert np.all(np.abs(run["tau"]) <= LIMITS)
    assert "integral" in run.arrays
