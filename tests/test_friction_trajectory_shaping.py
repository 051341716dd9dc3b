import numpy as np
import pytest

from satrise_drake.assembly import load_arm
from satrise_drake.systems import (
    DesiredTrajectory,
    FrictionParams,
    InertiaShaping,
    JointFriction,
    TrajectoryParams,
    friction_torque,
)

PARAMS = FrictionParams(stribeck_nm=[1.5, 0.2], stribeck_fast_s_per_rad=[20, 30],
                        stribeck_slow_s_per_rad=[5, 4], coulomb_nm=[7.0, 0.6],
                        coulomb_sharpness_s_per_rad=[20, 25], viscous_nm_s_per_rad=[4.6, 0.3])


def test_friction_is_the_section_vi_model():
    friction = JointFriction(PARAMS)
    context = friction.CreateDefaultContext()
    for v in ([0.0, 0.0], [0.05, -0.02], [-2.0, 3.0], [10.0, -10.0]):
        v = np.array(v)
        friction.get_state_input_port().FixValue(context, np.concatenate([[0.3, -0.2], v]))
        g1, g2, g3 = np.array([1.5, 0.2]), np.array([20, 30]), np.array([5, 4])
        g4, g5, g6 = np.array([7.0, 0.6]), np.array([20, 25]), np.array([4.6, 0.3])
        expected = g1 * (np.tanh(g2 * v) - np.tanh(g3 * v)) + g4 * np.tanh(g5 * v) + g6 * v
        out = friction.get_generalized_force_output_port().Eval(context)
        np.testing.assert_allclose(out, -expected, rtol=1e-12, atol=1e-15)
        assert np.all(out * v <= 0)  # dissipative


def test_friction_validation_and_scaling():
    with pytest.raises(ValueError, match="friction 'coulomb_nm' must be >= 0"):
        JointFriction(FrictionParams(coulomb_nm=[-1.0, 0.0]))
    with pytest.raises(ValueError, match="g2 >= g3"):
        FrictionParams(stribeck_fast_s_per_rad=[1.0, 1.0]).arrays()
    with pytest.raises(ValueError, match="viscous_nm_s_per_rad' must have 2 entries"):
        FrictionParams(viscous_nm_s_per_rad=[1.0]).arrays()
    scaled = PARAMS.scaled([0.5, 2.0]).arrays()
    np.testing.assert_allclose(scaled["coulomb_nm"], [3.5, 1.2])
    np.testing.assert_allclose(scaled["viscous_nm_s_per_rad"], [2.3, 0.6])
    np.testing.assert_allclose(scaled["coulomb_sharpness_s_per_rad"], [20, 25])


def test_trajectory_is_the_paper_formula():
    trajectory = DesiredTrajectory()
    context = trajectory.CreateDefaultContext()
    for t in (0.0, 1.3, 4.0, 17.25):
        context.SetTime(t)
        q_deg = (45 + 60 * np.sin(2 * t)) * (1 - np.exp(-0.01 * t ** 3))
        state = trajectory.get_desired_state_output_port().Eval(context)
        np.testing.assert_allclose(state[:2], np.radians([q_deg, q_deg]), atol=1e-15)
    context.SetTime(0.0)
    np.testing.assert_allclose(trajectory.get_desired_state_output_port().Eval(context), 0.0)


@pytest.mark.parametrize("t", [0.3, 1.7, 3.2, 6.0, 12.5])
def test_trajectory_derivatives_against_finite_differences(t):
    trajectory = DesiredTrajectory(TrajectoryParams(offset_deg=[45, -10], amplitude_deg=[60, 30],
                                                    frequency_rad_s=[2, 3.5], ramp_per_s3=[0.01, 0.2]))
    h = 1e-4
    d = trajectory.derivatives(t)
    for k in range(1, 5):
        lower = trajectory.derivatives(t - h, k - 1)[k - 1]
        upper = trajectory.derivatives(t + h, k - 1)[k - 1]
        fd = (upper - lower) / (2 * h)
        np.testing.assert_allclose(d[k], fd, rtol=1e-6, atol=1e-6)
    context = trajectory.CreateDefaultContext()
    context.SetTime(t)
    np.testing.assert_allclose(trajectory.get_desired_acceleration_output_port().Eval(context), d[2])
    # desired_state is written out separately (it is the hot path): rows 0 and 1 of d.
    np.testing.assert_allclose(trajectory.get_desired_state_output_port().Eval(context),
                               np.concatenate([d[0], d[1]]), rtol=1e-13, atol=1e-15)
    with pytest.raises(ValueError, match="max_order"):
        trajectory.derivatives(t, 5)


def test_inertia_shaping_applies_the_mass_matrix():
    plant = load_arm("two_link_arm.urdf")
    shaping = InertiaShaping(plant)
    context = shaping.CreateDefaultContext()
    q, u = np.array([0.4, 1.1]), np.array([30.0, -7.0])
    shaping.get_estimated_state_input_port().FixValue(context, np.concatenate([q, [1.0, 2.0]]))
    shaping.get_control_input_port().FixValue(context, u)
    c2 = np.cos(q[1])
    m = np.array([[1.05 + 0.02 * c2, 0.09 + 0.01 * c2], [0.09 + 0.01 * c2, 0.09]])
    np.testing.assert_allclose(shaping.get_generalized_force_output_port().Eval(context), m @ u)


def test_friction_coefficients_live_in_the_context():
    friction = JointFriction(PARAMS)
    context = friction.CreateDefaultContext()
    state = np.array([0.0, 0.0, 0.4, -0.7])
    friction.get_state_input_port().FixValue(context, state)
    before = friction.get_generalized_force_output_port().Eval(context).copy()
    heavier = PARAMS.scaled([2.0, 3.0])
    friction.set_friction(context, heavier)
    after = friction.get_generalized_force_output_port().Eval(context)  # not a stale cache
    expected = -friction_torque(heavier.arrays(), state[2:])
    np.testing.assert_allclose(after, expected, rtol=1e-12)
    assert not np.allclose(after, before)
    assert friction.friction(context) == heavier
    assert friction.friction(friction.CreateDefaultContext()) == PARAMS  # defaults untouched
    with pytest.raises(ValueError, match="must have 2 entries"):
        friction.set_friction(context, FrictionParams(coulomb_nm=[1.0]))
