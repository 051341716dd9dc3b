"""The builder helper closes the loop on other plants: a one-link and a three-link arm."""

import numpy as np
import pytest
from helpers import chain_urdf
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.assembly import add_tracking_loop
from satrise_drake.runs import configure_simulator
from satrise_drake.systems import (
    DesiredTrajectory,
    FrictionParams,
    JointFriction,
    SaturatedRiseController,
    SaturatedRiseGains,
    TrajectoryParams,
)


def close_loop(n, duration, q0_offset):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModelsFromString(chain_urdf(n), "urdf")
    plant.Finalize()
    gains = SaturatedRiseGains(alpha1=[6.0] * n, alpha2=[8.0] * n, alpha3=[45.0] * n,
                               gamma1=[40.0] * n, gamma2=[20.0] * n, beta=[3.0] * n)
    trajectory = DesiredTrajectory(TrajectoryParams(
        offset_deg=[20.0] * n, amplitude_deg=[30.0] * n, frequency_rad_s=[1.5] * n,
        ramp_per_s3=[0.5] * n))
    friction = JointFriction(FrictionParams(
        stribeck_nm=[0.0] * n, stribeck_fast_s_per_rad=[20.0] * n,
        stribeck_slow_s_per_rad=[5.0] * n, coulomb_nm=[0.2] * n,
        coulomb_sharpness_s_per_rad=[20.0] * n, viscous_nm_s_per_rad=[0.1] * n))
    limits = [20.0] * n
    loop = add_tracking_loop(builder, plant, SaturatedRiseController(gains),
                             trajectory=trajectory, torque_limits=limits, friction=friction)
    diagram = builder.Build()
    # Accuracy in the Context (witness isolation), switch resolution 0.1 ms:
    simulator = configure_simulator(Simulator(diagram))
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), np.full(n, q0_offset))
    simulator.AdvanceTo(duration)
    state = loop.loggers["state"].FindLog(context).data().T
    desired = loop.loggers["desired_state"].FindLog(context).data().T
    tau = loop.loggers["torque"].FindLog(context).data().T
    e1 = desired[:, :n] - state[:, :n]
    controller_context = loop.controller.GetMyContextFromRoot(context)
    return e1, tau, limits, loop.controller.switch_counts(controller_context)


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 3])
def test_loop_tracks_on_other_arms(n):
    e1, tau, limits, switches = close_loop(n, duration=4.0, q0_offset=0.5)
    assert np.all(np.isfinite(e1))
    assert np.max(np.abs(e1[0])) == pytest.approx(0.5)
    final = np.degrees(np.abs(e1[-500:])).max(axis=0)   # last 0.5 s
    assert np.all(final < 0.5), final
    assert np.all(np.abs(tau) <= np.array(limits) + 1e-9)
    assert switches.shape == (n,) and np.all(switches > 0)


def test_builder_checks_sizes():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModelsFromString(chain_urdf(3), "urdf")
    plant.Finalize()
    three = TrajectoryParams(*([[0.0] * 3] * 4))
    with pytest.raises(ValueError, match="torque_limits must hold 3"):
        add_tracking_loop(builder, plant, SaturatedRiseController(SaturatedRiseGains()),
                          trajectory=DesiredTrajectory(three), torque_limits=[1.0, 1.0])
    with pytest.raises(ValueError, match="trajectory has 2 joints, the plant 3"):
        add_tracking_loop(builder, plant, SaturatedRiseController(SaturatedRiseGains()),
                          trajectory=DesiredTrajectory(), torque_limits=[1.0] * 3)
    with pytest.raises(ValueError, match="'estimated_state' is sized for 2 joints, the plant "
                                         "has 3"):
        add_tracking_loop(builder, plant, SaturatedRiseController(SaturatedRiseGains()),
                          trajectory=DesiredTrajectory(three), torque_limits=[1.0] * 3)
