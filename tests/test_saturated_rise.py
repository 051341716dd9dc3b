"""The controller alone: ports, derivatives against eqs. (5)-(12) by hand, bounds, modes."""

import numpy as np
import pytest

from satrise_drake.systems import SaturatedRiseController, SaturatedRiseGains, StateProjection

GAINS = SaturatedRiseGains()
A1, A2, A3 = np.array([6.2, 6.0]), np.array([8.0, 11.0]), np.array([45.0, 45.0])
G1, G2, B = np.array([52.0, 13.0]), np.array([22.0, 19.0]), np.array([3.8, 3.8])


def fixed_context(controller, x, xd, filter_state=None):
    context = controller.CreateDefaultContext()
    controller.get_estimated_state_input_port().FixValue(context, x)
    controller.get_desired_state_input_port().FixValue(context, xd)
    if filter_state is not None:
        context.SetContinuousState(filter_state)
    return context


def hand_derivatives(x, xd, tanh_e_f, tanh_v, sign=None):
    """Eqs. (5), (6), (8) and (12) written out, returning d/dt of Tanh(e_f) and Tanh(v)."""
    q, qd = x[:2], x[2:]
    e1 = xd[:2] - q                                           # (5)
    e1dot = xd[2:] - qd
    e2 = e1dot + A1 * np.tanh(e1) + tanh_e_f                  # (6)
    e_f = np.arctanh(tanh_e_f)
    v = np.arctanh(tanh_v)
    e_f_dot = np.cosh(e_f) ** 2 * (-G1 * e2 + np.tanh(e1) - G2 * tanh_e_f)      # (8)
    sgn = np.sign(e2) if sign is None else sign
    v_dot = np.cosh(v) ** 2 * (A2 * np.tanh(e2) + A3 * e2 + B * sgn
                               - A1 * np.cosh(e1) ** -2 * e2 + G2 * e2)         # (12)
    # d tanh(x)/dt = x' / cosh^2(x)
    return e1, e2, e_f_dot / np.cosh(e_f) ** 2, v_dot / np.cosh(v) ** 2, e_f_dot, v_dot


def test_ports():
    c = SaturatedRiseController(GAINS)
    assert c.get_input_port(0).get_name() == "estimated_state"
    assert c.get_input_port(1).get_name() == "desired_state"
    assert c.get_output_port(0).get_name() == "control"
    assert c.get_output_port(1).get_name() == "signals"
    assert c.get_input_port(0).size() == 4 and c.get_output_port(1).size() == 8
    assert c.num_continuous_states() == 4
    # u depends on the state alone (no algebraic loop through the plant).
    assert not c.HasDirectFeedthrough(0, 0) and not c.HasDirectFeedthrough(1, 0)


@pytest.mark.parametrize("sign_mode", ["plain", "witness"])
def test_derivatives_match_equations_in_tanh_coordinates(sign_mode):
    rng = np.random.default_rng(1)
    c = SaturatedRiseController(GAINS, sign_mode=sign_mode)
    for _ in range(20):
        x, xd = rng.normal(size=4), rng.normal(size=4)
        s = rng.uniform(-0.95, 0.95, size=4)
        context = fixed_context(c, x, xd, s)
        e1, e2, sf_dot, sv_dot, _, _ = hand_derivatives(x, xd, s[:2], s[2:])
        if sign_mode == "witness":
            # The derivative uses the held mode, which is set from e2 at initialization.
            c.set_sign_mode_values(context, np.sign(e2))
        derivatives = c.EvalTimeDerivatives(context).CopyToVector()
        np.testing.assert_allclose(derivatives, np.concatenate([sf_dot, sv_dot]), rtol=1e-12)
        signals = c.get_signals_output_port().Eval(context)
        np.testing.assert_allclose(signals, np.concatenate([e1, e2, s[:2], s[2:]]), rtol=1e-12)
        np.testing.assert_allclose(c.get_control_output_port().Eval(context), G1 * s[2:])  # (11)


def test_derivatives_match_equations_in_raw_coordinates():
    rng = np.random.default_rng(2)
    c = SaturatedRiseController(GAINS, projection=StateProjection("raw", 2.0, 3.0), sign_mode="plain")
    for _ in range(20):
        x, xd = rng.normal(size=4), rng.normal(size=4)
        raw = np.concatenate([rng.uniform(-1.9, 1.9, 2), rng.uniform(-2.9, 2.9, 2)])
        context = fixed_context(c, x, xd, raw)
        *_, e_f_dot, v_dot = hand_derivatives(x, xd, np.tanh(raw[:2]), np.tanh(raw[2:]))
        np.testing.assert_allclose(c.EvalTimeDerivatives(context).CopyToVector(),
                                   np.concatenate([e_f_dot, v_dot]), rtol=1e-12)
        np.testing.assert_allclose(c.get_control_output_port().Eval(context), G1 * np.tanh(raw[2:]))


def test_witness_mode_uses_the_held_sign_not_the_current_one():
    x, xd = np.zeros(4), np.array([0.0, 0.0, 0.1, -0.1])  # e2 = (0.1, -0.1)
    c = SaturatedRiseController(GAINS, sign_mode="witness")
    context = fixed_context(c, x, xd)
    c.set_sign_mode_values(context, [-1.0, 1.0])  # opposite of sgn(e2)
    e2 = np.array([0.1, -0.1])
    expected = A2 * np.tanh(e2) + A3 * e2 + B * np.array([-1, 1]) - A1 * e2 + G2 * e2
    np.testing.assert_allclose(c.EvalTimeDerivatives(context).CopyToVector()[2:], expected)
    plain = SaturatedRiseController(GAINS, sign_mode="plain")
    expected_plain = A2 * np.tanh(e2) + A3 * e2 + B * np.sign(e2) - A1 * e2 + G2 * e2
    np.testing.assert_allclose(
        plain.EvalTimeDerivatives(fixed_context(plain, x, xd)).CopyToVector()[2:], expected_plain)
    assert len(c.GetWitnessFunctions(context)) == 2
    assert len(plain.GetWitnessFunctions(fixed_context(plain, x, xd))) == 0


def test_projection_zeroes_the_outward_derivative_and_bounds_u():
    c = SaturatedRiseController(GAINS)
    # Large negative tracking error: e2 < 0 drives Tanh(e_f) up, Tanh(v) down.
    x, xd = np.array([2 * np.pi, -np.pi, 0, 0]), np.zeros(4)
    context = fixed_context(c, x, xd, [1.0, 0.3, -1.0, 0.2])
    d = c.EvalTimeDerivatives(context).CopyToVector()
    assert d[0] == 0.0 and d[2] == 0.0          # joint 1 pinned at the box, pushing outward
    assert d[1] != 0.0 and d[3] != 0.0          # joint 2 inside the box
    # A state that overshot the box (an integrator step past it) is clamped in the law.
    context.SetContinuousState([1.0, 0.0, -1.0004, 1.0002])
    u = c.get_control_output_port().Eval(context)
    np.testing.assert_allclose(u, [-52.0, 13.0])
    assert np.all(np.abs(u) <= G1)
    # Inward derivatives at the box are kept.
    context = fixed_context(c, -x, xd, [1.0, 0.0, -1.0, 0.0])
    d = c.EvalTimeDerivatives(context).CopyToVector()
    assert d[0] < 0 and d[2] > 0


def test_finite_bounds_in_both_coordinates_are_the_same_box():
    x, xd = np.array([2 * np.pi, -np.pi, 0, 0]), np.zeros(4)
    tanh_c = SaturatedRiseController(GAINS, projection=StateProjection("tanh", 2.0, 3.0))
    raw_c = SaturatedRiseController(GAINS, projection=StateProjection("raw", 2.0, 3.0))
    tc = fixed_context(tanh_c, x, xd, np.tanh([5.0, 0.0, -5.0, 0.0]))
    rc = fixed_context(raw_c, x, xd, [5.0, 0.0, -5.0, 0.0])
    np.testing.assert_allclose(tanh_c.get_control_output_port().Eval(tc),
                               raw_c.get_control_output_port().Eval(rc))
    np.testing.assert_allclose(tanh_c.get_control_output_port().Eval(tc)[0], -52 * np.tanh(3.0))
    np.testing.assert_allclose(tanh_c.filter_states(tc)[0], [np.tanh(2.0), 0.0])


def test_initial_state_defaults_to_zero_control_and_is_settable():
    c = SaturatedRiseController(GAINS)
    context = fixed_context(c, np.zeros(4), np.zeros(4))
    np.testing.assert_array_equal(c.get_control_output_port().Eval(context), [0.0, 0.0])
    c2 = SaturatedRiseController(GAINS, initial_e_f=[0.5, 0.0], initial_v=[0.2, -0.1])
    context = fixed_context(c2, np.zeros(4), np.zeros(4))
    np.testing.assert_allclose(context.get_continuous_state_vector().CopyToVector(),
                               np.tanh([0.5, 0.0, 0.2, -0.1]))
    c2.set_initial_filter_state(context, v=[np.inf, 0.0])
    np.testing.assert_allclose(c2.get_control_output_port().Eval(context), [52.0, 0.0])
    with pytest.raises(ValueError, match="initial_v"):
        SaturatedRiseController(GAINS, initial_v=[0.0])


def test_any_number_of_joints():
    for n in (1, 3, 6):
        gains = SaturatedRiseGains(*[[value] * n for value in (6.0, 8.0, 45.0, 10.0, 20.0, 3.0)])
        c = SaturatedRiseController(gains)
        assert c.get_control_output_port().size() == n
        context = fixed_context(c, np.ones(2 * n), np.zeros(2 * n), np.full(2 * n, 0.5))
        assert c.EvalTimeDerivatives(context).size() == 2 * n
    with pytest.raises(ValueError, match="sign_mode"):
        SaturatedRiseController(GAINS, sign_mode="sometimes")


def test_a_witness_is_e2_and_an_exact_zero_sits_on_the_held_signs_side():
    """The witness Drake calls (``_CalcE2Witness``) is e2_i; an e2_i of exactly 0 is reported
    as the smallest double on the side of the held sign, so a crossing is a strict change of
    side whatever the step lands on."""
    c = SaturatedRiseController(GAINS)
    x = np.array([0.3, -0.2, 0.1, 0.4])
    context = fixed_context(c, x, x, np.zeros(4))  # e1 = e1' = 0, Tanh(e_f) = 0: e2 = 0
    for held in ([1.0, -1.0], [-1.0, 1.0]):
        c.set_sign_mode_values(context, held)
        values = np.array([c._CalcE2Witness(i, context) for i in range(2)])
        np.testing.assert_array_equal(np.sign(values), held)
        assert np.all(np.abs(values) < 1e-300)
    context = fixed_context(c, x, x + [0.0, 0.0, 0.5, -0.7], np.zeros(4))  # e2 = e1'
    c.set_sign_mode_values(context, [1.0, 1.0])
    np.testing.assert_array_equal([c._CalcE2Witness(i, context) for i in range(2)], [0.5, -0.7])


def test_after_the_switches_of_a_run_the_held_sign_is_the_sign_of_e2():
    """In a closed loop with many switches, the witness events keep the mode equal to
    sgn(e2): the law's derivative at the run's end is eq. (12) with the current sgn(e2)
    (the plain form's), and every switch was counted."""
    from satrise_drake.assembly import build_experiment, load_scenario
    from satrise_drake.runs.simulate import make_simulator

    scenario = load_scenario().with_run_window(0.5, 0.2)
    scenario.initial_position_deg = [20.0, -10.0]
    experiment = build_experiment(scenario, log=False)
    simulator = make_simulator(experiment)
    simulator.Initialize()
    law = experiment.loop.controller
    plain = SaturatedRiseController(GAINS, sign_mode="plain")
    checked = 0
    for t in np.linspace(0.05, 0.5, 10):
        simulator.AdvanceTo(t)
        context = law.GetMyContextFromRoot(simulator.get_context())
        held = law.EvalTimeDerivatives(context).CopyToVector()
        inputs = [port.Eval(context) for port in (law.get_estimated_state_input_port(),
                                                  law.get_desired_state_input_port())]
        e2 = law.get_signals_output_port().Eval(context)[2:4]
        if np.min(np.abs(e2)) < 1e-9:
            continue  # on a switch: either sign is right
        now = fixed_context(plain, *inputs, context.get_continuous_state_vector().CopyToVector())
        np.testing.assert_allclose(held, plain.EvalTimeDerivatives(now).CopyToVector(),
                                   rtol=1e-12, atol=1e-12)
        checked += 1
    assert checked >= 8
    counts = law.switch_counts(law.GetMyContextFromRoot(simulator.get_context()))
    assert counts[0] >= 20, counts
