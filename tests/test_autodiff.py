"""Scalar conversion: every system of the package converts to AutoDiffXd, computes the same
values there, and its derivatives agree with finite differences of the float system."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff

from satrise_drake.assembly.experiment import build_experiment, set_context
from satrise_drake.assembly.registry import controller_names
from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.systems import SaturatedRiseController, SaturatedRiseGains
from satrise_drake.systems.disturbance import DisturbanceTorque
from satrise_drake.systems.gains import StateProjection
from satrise_drake.systems.sensors import PositionFreeze, PositionNoise

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("coordinates", ["tanh", "raw"])
@pytest.mark.parametrize("sign_mode", ["witness", "plain"])
def test_the_law_converts_and_its_jacobian_is_the_float_laws(coordinates, sign_mode):
    gains = SaturatedRiseGains(alpha1=[6.2, 6.0], alpha2=[8.0, 11.0], alpha3=[45.0, 45.0],
                               gamma1=[52.0, 13.0], gamma2=[22.0, 19.0], beta=[3.8, 3.8])
    law = SaturatedRiseController(gains, projection=StateProjection(coordinates=coordinates),
                                  sign_mode=sign_mode)
    law_ad = law.ToAutoDiffXd()
    assert law_ad.num_continuous_states() == 4
    x = RNG.uniform(-0.6, 0.6, 4)
    estimated, desired = RNG.uniform(-1, 1, 4), RNG.uniform(-1, 1, 4)
    context = law_ad.CreateDefaultContext()
    law_ad.get_estimated_state_input_port().FixValue(context, InitializeAutoDiff(estimated,
                                                                                 8, 0))
    law_ad.get_desired_state_input_port().FixValue(context, desired.astype(float))
    seeded = InitializeAutoDiff(x, 8, 4)
    context.SetContinuousState(seeded)
    # The held sign of the witness mode, as the float law would hold it at this point.
    float_context = law.CreateDefaultContext()
    law.get_estimated_state_input_port().FixValue(float_context, estimated)
    law.get_desired_state_input_port().FixValue(float_context, desired)
    float_context.SetContinuousState(x)
    signs = np.sign(law.terms(float_context).e2)
    law.set_sign_mode_values(float_context, signs)
    context.SetDiscreteState(0, [AutoDiffXd(v) for v in np.concatenate([signs, np.zeros(2)])])
    derivative = law_ad.EvalTimeDerivatives(context).CopyToVector()
    value = law.EvalTimeDerivatives(float_context).CopyToVector()
    np.testing.assert_allclose(ExtractValue(derivative).ravel(), value, rtol=1e-14, atol=1e-14)
    jacobian = ExtractGradient(derivative)

    def f(z):  # the float law at (estimated, x) = z, the sign held (or, plain, unchanged)
        c = law.CreateDefaultContext()
        law.get_estimated_state_input_port().FixValue(c, z[:4])
        law.get_desired_state_input_port().FixValue(c, desired)
        c.SetContinuousState(z[4:])
        law.set_sign_mode_values(c, signs)
        return law.EvalTimeDerivatives(c).CopyToVector()

    z = np.concatenate([estimated, x])
    h = 1e-6
    numeric = np.column_stack([(f(z + h * e) - f(z - h * e)) / (2 * h) for e in np.eye(8)])
    np.testing.assert_allclose(jacobian, numeric, rtol=1e-6, atol=1e-6 * np.abs(numeric).max())


@pytest.mark.parametrize("scenario_name", ["paper-experiment", "paper-experiment-hardware"])
@pytest.mark.parametrize("controller", controller_names())
def test_every_scenario_diagram_converts(scenario_name, controller):
    scenario = load_scenario(scenario_name)
    experiment = build_experiment(scenario, controller)
    diagram = experiment.diagram
    context = diagram.CreateDefaultContext()
    set_context(experiment, context, scenario)
    converted = diagram.ToAutoDiffXd()
    ad_context = converted.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    x = context.get_continuous_state_vector().CopyToVector()
    ad_context.SetContinuousState(InitializeAutoDiff(x))
    derivative = converted.EvalTimeDerivatives(ad_context).CopyToVector()
    np.testing.assert_array_equal(ExtractValue(derivative).ravel(),
                                  diagram.EvalTimeDerivatives(context).CopyToVector())
    assert ExtractGradient(derivative).shape == (x.size, x.size)


def test_sensors_and_the_disturbance_convert():
    for system in (PositionFreeze(2, 0.5, 0.1, 1e-3), PositionNoise(2, 1e-5, 1e-3, seed=3),
                   DisturbanceTorque([1.0, 2.0], [3.0, 4.0], [0.5, 0.0], 0.2, 1.0)):
        converted = system.ToAutoDiffXd()
        context, float_context = converted.CreateDefaultContext(), system.CreateDefaultContext()
        for c in (context, float_context):
            c.SetTime(0.3)
        for i in range(system.num_input_ports()):
            values = RNG.uniform(-1, 1, system.get_input_port(i).size())
            system.get_input_port(i).FixValue(float_context, values)
            converted.get_input_port(i).FixValue(context, InitializeAutoDiff(values))
        for i in range(system.num_output_ports()):
            np.testing.assert_allclose(
                ExtractValue(converted.get_output_port(i).Eval(context)).ravel(),
                system.get_output_port(i).Eval(float_context), rtol=1e-15)
