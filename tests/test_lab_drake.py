"""The lab against Drake's own driver systems, in one process (``memq://``), in lockstep (the
robot advances one status period when a command comes): ``drive`` driving a robot whose
driver is Drake's (``LcmSubscriberSystem`` -> ``IiwaCommandReceiver`` in torque-only mode
-> ``SimIiwaDriver``, which compensates gravity, or straight to the actuators for a driver
that does not; ``IiwaStatusSender`` -> ``LcmPublisherSystem``), with both gravity
conventions; and the package's robot driven by Drake's ``IiwaCommandSender``."""

import numpy as np
import pytest
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcm
from pydrake.manipulation import (
    IiwaCommandReceiver,
    IiwaCommandSender,
    IiwaControlMode,
    IiwaDriver,
    IiwaStatusReceiver,
    IiwaStatusSender,
    SimIiwaDriver,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer

from satrise_drake.assembly.experiment import set_initial_state
from satrise_drake.assembly.loop import add_applied_forces
from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.lab.drive import DriveSettings, drive
from satrise_drake.lab.lockstep import lockstep
from satrise_drake.lab.messages import IIWA
from satrise_drake.lab.robot import RobotRun
from satrise_drake.lab.robot_side import build_robot
from satrise_drake.systems.friction import JointFriction

PERIOD = 1e-3


def panda(compensates: bool, duration=0.6):
    s = load_scenario("panda").with_run_window(duration, duration / 2)
    s = s.replace(control_period_s=PERIOD)
    s.driver.gravity_compensation = compensates
    return s


class DrakeRobot:
    """The scenario's arm (its plant and friction) behind Drake's driver systems; advances one
    period each time a command arrives (inside the controller's message handling)."""

    def __init__(self, scenario, lcm, *, compensates: bool):
        builder = DiagramBuilder()
        plant = scenario.load_arm(builder)
        n = plant.num_velocities()
        subscriber = builder.AddSystem(LcmSubscriberSystem.Make(
            "IIWA_COMMAND", lcmt_iiwa_command, lcm, use_cpp_serializer=True))
        receiver = builder.AddSystem(IiwaCommandReceiver(n, IiwaControlMode.kTorqueOnly))
        builder.Connect(subscriber.get_output_port(), receiver.get_message_input_port())
        split = builder.AddSystem(Demultiplexer([n, n]))
        builder.Connect(plant.get_state_output_port(), split.get_input_port())
        sender = builder.AddSystem(IiwaStatusSender(n))
        if compensates:
            self.model = scenario.load_arm()
            driver = builder.AddSystem(SimIiwaDriver(
                IiwaDriver(control_mode="torque_only", lcm_status_period=PERIOD), self.model))
            builder.Connect(plant.get_state_output_port(), driver.GetInputPort("state"))
            builder.Connect(receiver.get_commanded_torque_output_port(),
                            driver.GetInputPort("torque"))
            zeros = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
            builder.Connect(zeros.get_output_port(),
                            driver.GetInputPort("generalized_contact_forces"))
            builder.Connect(driver.GetOutputPort("actuation"), plant.get_actuation_input_port())
            torque = driver.GetOutputPort("torque_commanded")
        else:
            builder.Connect(receiver.get_commanded_torque_output_port(),
                            plant.get_actuation_input_port())
            torque = receiver.get_commanded_torque_output_port()
        add_applied_forces(builder, plant, JointFriction(scenario.friction, num_joints=n))
        for name in ("position_commanded", "position_measured"):
            builder.Connect(split.get_output_port(0), sender.GetInputPort(name))
        builder.Connect(split.get_output_port(1), sender.GetInputPort("velocity_estimated"))
        builder.Connect(torque, sender.GetInputPort("torque_commanded"))
        publisher = builder.AddSystem(LcmPublisherSystem.Make(
            "IIWA_STATUS", lcmt_iiwa_status, lcm, publish_period=PERIOD,
            use_cpp_serializer=True))
        builder.Connect(sender.get_output_port(), publisher.get_input_port())
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        set_initial_state(plant, self.simulator.get_mutable_context(), scenario)
        self.commands = 0
        lcm.Subscribe("IIWA_COMMAND", self._on_command)

    def start(self):
        self.simulator.Initialize()  # publishes the status of t = 0

    def _on_command(self, data):
        self.commands += 1
        t = self.simulator.get_context().get_time()
        self.simulator.AdvanceTo(t + PERIOD)  # publishes the status of t + PERIOD


def drive_drake_robot(scenario, *, compensates: bool):
    lcm = DrakeLcm("memq://")
    robot = DrakeRobot(scenario, lcm, compensates=compensates)
    result = drive(scenario, "saturated-rise", DriveSettings(lcm_url="memq://"), lcm=lcm,
                   on_listening=robot.start)
    while lcm.HandleSubscriptions(0) > 0:  # what the controller sent last
        pass
    return result, robot


@pytest.mark.parametrize("compensates", [True, False])
def test_drive_tracks_a_robot_behind_drakes_driver_with_either_gravity_convention(compensates):
    """Behind Drake's SimIiwaDriver (torque_only: it adds g(q) to every command) the drive
    sends no g_hat of its own; behind a driver that does not compensate, it adds g_hat: the
    same tracking as the package's own lockstep run (each command from its own status), to
    the rounding of the status's time stamp. The other convention, the wrong way round,
    leaves the arm tens of degrees off."""
    s = panda(compensates)
    result, robot = drive_drake_robot(s, compensates=compensates)
    assert result.stop.reason == "duration" and not result.stop.fault
    assert robot.commands == result.run.stats["samples"] + 3  # then the stop's zero torque
    reference = lockstep(s, "saturated-rise", delay_periods=0)
    np.testing.assert_allclose(result.run.summary.rms_error_deg,
                               reference.summary.rms_error_deg, rtol=0, atol=1e-3)
    assert max(result.run.summary.rms_error_deg) < 0.1

    wrong = panda(not compensates)  # the scenario says the other convention
    result, _ = drive_drake_robot(wrong, compensates=compensates)
    assert max(result.run.summary.rms_error_deg) > 10.0


def test_drakes_command_sender_drives_the_packages_robot():
    """A controller built from Drake's IiwaStatusReceiver and IiwaCommandSender (torque-only:
    no positions in its commands), answering each status with a torque of its own: the
    package's robot takes every command fresh, applies it on top of its gravity compensation
    from the next period on, and reports it as commanded."""
    s = panda(True, duration=0.05)
    robot = build_robot(s)
    run = RobotRun(robot, s)
    n = robot.num_joints
    builder = DiagramBuilder()
    receiver = builder.AddSystem(IiwaStatusReceiver(n))
    sender = builder.AddSystem(IiwaCommandSender(n, IiwaControlMode.kTorqueOnly))
    builder.Connect(receiver.GetOutputPort("time_measured"), sender.GetInputPort("time"))
    builder.ExportInput(receiver.get_input_port(), "status")
    builder.ExportInput(sender.GetInputPort("torque"), "torque")
    builder.ExportOutput(sender.get_output_port(), "command")
    controller = builder.Build()
    context = controller.CreateDefaultContext()
    run.simulator.Initialize()
    applied, commanded = [], []
    for k in range(20):
        status = IIWA.check_status(run.status(), n)
        controller.GetInputPort("status").FixValue(context, IIWA.status_value(status))
        torque = 0.1 * (k + 1) * np.arange(1, n + 1)
        controller.GetInputPort("torque").FixValue(context, torque)
        data = IIWA.command_bytes(controller.GetOutputPort("command").EvalAbstract(context))
        assert lcmt_iiwa_command.decode(data).num_joints == 0  # torques only
        run.advance((k + 1) * PERIOD)
        assert run.offer(data)  # the answer arrives in time for the next tick
        applied.append(run.port("applied_torque").copy())
        commanded.append(run.port("commanded_torque").copy())
    gravity_model = robot.driver_plant
    plant_context = gravity_model.CreateDefaultContext()
    counts = robot.counts(run.context)
    # Commands from the tick after the first: every one fresh.
    assert counts.fresh == 19 and counts.stale == 0 and counts.rejected == 0
    for k in range(1, 20):
        np.testing.assert_allclose(commanded[k], 0.1 * k * np.arange(1, n + 1))
    # The applied torque of the last period: the command plus g(q) at that tick's pose,
    # clamped at the actuators' limits.
    state = run.port("measured_state")
    gravity_model.SetPositions(plant_context, state[:n])
    g = -gravity_model.CalcGravityGeneralizedForces(plant_context)
    assert np.max(np.abs(g)) > 1.0  # the Panda's gravity is not small
    limits = s.actuator_limits_nm
    expected = np.clip(0.1 * 19 * np.arange(1, n + 1) + g, -limits, limits)
    assert np.sum(np.abs(expected) == limits) >= 1  # one clamped, one not
    np.testing.assert_allclose(applied[-1], expected, atol=0.05)


def test_the_pandas_messages_make_the_same_run_as_the_iiwas():
    """``driver.messages: panda``: Drake's PandaCommandReceiver / PandaStatusSender on the
    robot, PandaStatusReceiver / PandaCommandSender on the controller; the same arm, law and
    driver give the same run as over the iiwa's messages (the Panda's commands say nothing of
    the status they answer, so only their arrival makes them fresh)."""
    runs = {}
    for messages in ("iiwa", "panda"):
        s = panda(True, duration=0.2)
        s.driver.messages = messages
        runs[messages] = lockstep(s, "saturated-rise")
    np.testing.assert_allclose(runs["panda"].arrays["q"], runs["iiwa"].arrays["q"],
                               rtol=0, atol=1e-9)
    assert max(runs["panda"].summary.rms_error_deg) < 0.1
