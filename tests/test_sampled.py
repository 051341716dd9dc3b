"""Sampled-data controllers (trapezoidal rule, zero-order hold) and the sensor systems."""

import numpy as np
import pytest
from helpers import fixed
from pydrake.systems.analysis import Simulator

from satrise_drake.assembly import load_scenario
from satrise_drake.runs import simulate
from satrise_drake.systems import (
    AdaptiveGains,
    DesiredTrajectory,
    PidAntiWindupController,
    PidGains,
    SaturatedRiseController,
    SaturatedRiseGains,
)
from satrise_drake.systems.adaptive_bounded import AdaptiveBoundedTorqueController
from satrise_drake.systems.sensors import (
    BackwardDifferenceVelocity,
    EncoderQuantizer,
    PositionNoise,
    butterworth_coefficients,
)

T = 1e-3


def step(system, context):
    """Initialization and the first periodic update (at t = 0), by a Simulator."""
    simulator = Simulator(system, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.5 * T)
    return simulator


def test_sampled_rise_update_is_the_trapezoidal_rule_then_held():
    gains = SaturatedRiseGains()
    x, xd = np.array([0.3, -0.2, 0.1, 0.4]), np.array([0.0, 0.1, 0.2, -0.1])
    continuous = SaturatedRiseController(gains, sign_mode="plain")
    f0 = continuous.EvalTimeDerivatives(fixed(continuous, x, xd)).CopyToVector()
    sampled = SaturatedRiseController(gains, period=T)
    assert sampled.num_continuous_states() == 0
    context = fixed(sampled, x, xd)
    np.testing.assert_array_equal(sampled.get_control_output_port().Eval(context), 0.0)
    context = step(sampled, context).get_context()
    x1 = T * f0  # f_{-1} = f_0, so the first step is x0 + T/2 (f0 + f0)
    np.testing.assert_allclose(sampled.law_state(context), x1, rtol=1e-12)
    np.testing.assert_allclose(sampled.get_control_output_port().Eval(context),
                               [52.0, 13.0] * x1[2:], rtol=1e-12)
    # The held control does not follow the inputs between samples.
    sampled.get_estimated_state_input_port().FixValue(context, x + 1.0)
    np.testing.assert_allclose(sampled.get_control_output_port().Eval(context),
                               [52.0, 13.0] * x1[2:], rtol=1e-12)
    assert not sampled.HasDirectFeedthrough(0, 0)


def test_sampled_rise_integrates_by_the_trapezoidal_rule_sample_after_sample():
    """``x_{k+1} = x_k + T/2 (f_k + f_{k-1})`` with ``f_k`` the law's integrand at ``x_k``
    (the continuous form's derivative, same inputs), over several samples: from the second
    on, the trapezoid and forward Euler part."""
    gains = SaturatedRiseGains()
    x, xd = np.array([0.3, -0.2, 0.1, 0.4]), np.array([0.0, 0.1, 0.2, -0.1])
    continuous = SaturatedRiseController(gains, sign_mode="plain")
    integrand = fixed(continuous, x, xd)

    def f(state):
        integrand.SetContinuousState(state)
        return continuous.EvalTimeDerivatives(integrand).CopyToVector()

    sampled = SaturatedRiseController(gains, period=T)
    simulator = Simulator(sampled, fixed(sampled, x, xd))
    simulator.Initialize()
    state, previous, euler = np.zeros(4), None, np.zeros(4)
    for k in range(6):
        simulator.AdvanceTo((k + 0.5) * T)  # the sample at k T has run
        f_k = f(state)
        previous = f_k if previous is None else previous
        state, previous = state + 0.5 * T * (f_k + previous), f_k
        euler = euler + T * f(euler)
        np.testing.assert_allclose(sampled.law_state(simulator.get_context()), state,
                                   rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(state - euler)) > 1e-6  # the two rules differ here


def test_the_sampled_loop_updates_the_law_and_the_hold_once_every_period():
    """In a sampled loop the law's output ``u`` and the held torque change at the samples
    t_k = k T only, and at every one of them (logged four times a period: a logger at t_k
    publishes before the sample's update, so a change shows at t_k + T/4). 12 ms, while u
    rises towards its bound gamma1."""
    scenario = load_scenario().with_run_window(0.012, 0.006)
    scenario.initial_position_deg = [20.0, -10.0]
    scenario.control_period_s = T
    scenario.simulation.log_period_s = T / 4
    run = simulate(scenario)
    samples = round(scenario.duration_s / T)
    for name in ("u", "tau"):
        changed = run.t[1:][np.any(np.diff(run[name], axis=0) != 0.0, axis=1)]
        np.testing.assert_allclose(changed / T - 0.25, np.round(changed / T - 0.25),
                                   atol=1e-6, err_msg=name)
        assert len(changed) >= samples - 1, (name, len(changed), samples)


@pytest.mark.slow
def test_sampled_pid_and_adaptive_hold_their_torque():
    pid = PidAntiWindupController(PidGains(kp=[100, 10], ki=[50, 5], kd=[10, 1]), [60, 15], period=T)
    x, xd = np.array([0.1, -0.2, 0.5, 0.0]), np.array([0.2, 0.1, 0.0, 1.0])
    context = step(pid, fixed(pid, x, xd)).get_context()
    e1 = xd[:2] - x[:2]
    np.testing.assert_allclose(pid.law_state(context), T * e1)
    tau = np.array([100, 10]) * e1 + np.array([50, 5]) * T * e1 + np.array([10, 1]) * (xd[2:] - x[2:])
    np.testing.assert_allclose(pid.get_control_output_port().Eval(context), tau)
    bounds = DesiredTrajectory().derivative_bounds(30.0)
    adaptive = AdaptiveBoundedTorqueController(AdaptiveGains(), [60, 15], bounds[1], bounds[2],
                                               period=T)
    context = fixed(adaptive, x, xd, [1.0, -1.0])
    theta0 = adaptive.law_state(context)
    context = step(adaptive, context).get_context()
    assert np.all(adaptive.estimates(context) >= AdaptiveGains().theta_lower)
    assert not np.allclose(adaptive.law_state(context), theta0)
    assert np.all(np.abs(adaptive.get_control_output_port().Eval(context)) <= adaptive.torque_bound)


def test_quantizer_and_noise():
    quantizer = EncoderQuantizer(2, 614400)
    context = quantizer.CreateDefaultContext()
    d = 2 * np.pi / 614400
    # Rounded, not floored or truncated: 10.6 -> 11, -3.4 -> -3, 10.4 -> 10, -3.6 -> -4.
    quantizer.get_input_port().FixValue(context, [10.6 * d, -3.4 * d, 1.5, -2.5])
    np.testing.assert_allclose(quantizer.get_output_port().Eval(context), [11 * d, -3 * d, 1.5, -2.5])
    quantizer.get_input_port().FixValue(context, [10.4 * d, -3.6 * d, 1.5, -2.5])
    np.testing.assert_allclose(quantizer.get_output_port().Eval(context), [10 * d, -4 * d, 1.5, -2.5])
    noise = PositionNoise(2, [1e-3, 2e-3], T, seed=7)
    context = noise.CreateDefaultContext()
    noise.get_input_port().FixValue(context, np.zeros(4))
    context.SetTime(0.0105)
    a = noise.get_output_port().Eval(context).copy()
    context.SetTime(0.0109)
    np.testing.assert_array_equal(noise.get_output_port().Eval(context), a)  # same sample
    context.SetTime(0.0111)
    assert not np.array_equal(noise.get_output_port().Eval(context), a)
    assert np.all(a[2:] == 0) and np.all(a[:2] != 0)
    draws = np.array([noise.draw(k * T) for k in range(4000)])
    np.testing.assert_allclose(draws.std(axis=0), [1e-3, 2e-3], rtol=0.05)
    np.testing.assert_array_equal(PositionNoise(2, [1e-3, 2e-3], T, seed=7).draw(0.5), noise.draw(0.5))


def test_butterworth_filter_has_unit_dc_gain_and_the_cutoff():
    b, a = butterworth_coefficients(100.0, 1 / np.sqrt(2), T)
    assert b.sum() / a.sum() == pytest.approx(1.0)
    z = np.exp(1j * 2 * np.pi * 100.0 * T)
    gain = abs(np.polyval(b, z) / np.polyval(a, z))
    assert gain == pytest.approx(1 / np.sqrt(2), rel=1e-6)   # -3 dB at the (prewarped) cut-off
    with pytest.raises(ValueError, match="Nyquist"):
        butterworth_coefficients(600.0, 0.7, T)


def test_backward_difference_tracks_a_ramp():
    for cutoff in (None, 100.0):
        estimator = BackwardDifferenceVelocity(2, T, cutoff_hz=cutoff)
        port = estimator.get_input_port()
        context = estimator.CreateDefaultContext()
        port.FixValue(context, np.zeros(4))
        simulator = Simulator(estimator, context)
        simulator.Initialize()
        context = simulator.get_mutable_context()
        for k in range(1, 400):
            simulator.AdvanceTo((k - 0.5) * T)  # the update at (k-1) T has run
            port.FixValue(context, [2.0 * k * T, -0.5 * k * T, 0, 0])
            out = estimator.get_output_port().Eval(context)  # what a sample at k T reads
        np.testing.assert_allclose(out[2:], [2.0, -0.5], rtol=1e-6)
        np.testing.assert_allclose(out[:2], [2.0 * 399 * T, -0.5 * 399 * T])


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["saturated-rise", "pid-antiwindup", "adaptive-bounded"])
def test_sampled_form_approaches_the_continuous_one(controller):
    scenario = load_scenario()
    scenario.initial_position_deg = [30.0, -20.0]
    continuous = simulate(scenario, controller, duration_s=1.0)
    deviations = []
    for period in (4e-3, 1e-3, 2.5e-4):
        scenario.control_period_s = period
        sampled = simulate(scenario, controller, duration_s=1.0)
        assert sampled.summary.all_finite
        deviations.append(np.degrees(np.max(np.abs(sampled["q"] - continuous["q"]))))
    assert deviations[2] < deviations[0] and deviations[2] < 0.5, deviations


@pytest.mark.slow
def test_hardware_scenario_runs_every_controller():
    scenario = load_scenario("paper-experiment-hardware")
    assert scenario.control_period_s == 1e-3 and scenario.sensors["encoder"].counts_per_rev == 614400
    for controller in ("saturated-rise", "pid-antiwindup", "adaptive-bounded"):
        run = simulate(scenario, controller, duration_s=0.5)
        assert run.summary.all_finite
        assert np.all(np.abs(run["tau"]) <= [60.0, 15.0])
        d = 2 * np.pi / 614400
        counts = run["q_measured"] / d
        # The encoder comes after the noise in the chain: what the controller reads are
        # whole counts.
        np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
        assert np.std(run["q_measured"] - run["q"]) < 5e-5


def test_sensors_need_a_sampled_loop(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("sensors:\n  encoder:\n    counts_per_rev: 1000\n")
    with pytest.raises(ValueError, match="control_period_s"):
        load_scenario(str(path))
    path.write_text("control_period_s: -0.001\n")
    with pytest.raises(ValueError, match="'control_period_s' must be >= 0"):
        load_scenario(str(path))
