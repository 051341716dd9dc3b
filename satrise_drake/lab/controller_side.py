"""The controller side: a registered controller in its sampled form, with the same torque
path as in simulation, behind Drake's driver systems, and no plant.

.. code-block:: text

    status --> IiwaStatusReceiver --position_measured, velocity_estimated--> estimated_state
                                                                                  |
      +---------------------------------------------------------------------------+
      v
    controller (sampled) --control--> [tau = M_hat(q) u (+ g_hat)] --torque--> IiwaCommandSender --> command
      ^                                                                 ^         (torque_only)
    DesiredTrajectory --desired_state                   command_time ---+ (the status answered)

With ``driver.messages: panda``, Drake's ``PandaStatusReceiver`` and ``PandaCommandSender``
(torque mode). ``g_hat`` is added only where the scenario asks for gravity feedforward and
its driver does not compensate gravity itself (``assembly.driver``). The run (``lab.drive``)
fixes ``status`` from each checked status (``lab.messages``) and ``command_time`` from its
``utime``, and samples the law at the status's time, as it samples in ``simulate``.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer

from satrise_drake.assembly.driver import check_driven
from satrise_drake.assembly.experiment import controller_block, with_controller_block
from satrise_drake.assembly.loop import add_torque_path
from satrise_drake.assembly.registry import controller_spec
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.lab.messages import Messages, messages_of
from satrise_drake.systems.trajectory import DesiredTrajectory


@dataclass
class DriveController:
    """The controller side's diagram (inputs ``status``, ``command_time``; outputs
    ``command``, ``torque``, ``control``, ``desired_state``, ``estimated_state``,
    ``torque_measured``) and its parts."""

    scenario: Scenario
    controller_name: str
    diagram: Diagram
    law: object
    num_joints: int
    messages: Messages
    # The controller's model (M_hat, g_hat): Drake's InverseDynamics keeps only a pointer.
    controller_plant: object

    @property
    def period_s(self) -> float:
        """The law's sample period (the scenario's control period)."""
        return self.scenario.control_period_s

    @property
    def status_period_s(self) -> float:
        """The period the driver's statuses come at."""
        return self.scenario.driver.status_period_s(self.period_s)


def build_drive_controller(scenario: Scenario, controller: str) -> DriveController:
    """The controller side of ``scenario`` with the registered ``controller``.

    Raises:
        ValueError: the scenario is continuous, or the controller does not apply.
    """
    check_driven(scenario.driver, scenario.control_period_s)
    s = with_controller_block(scenario, controller)
    spec = controller_spec(controller)
    block, _ = controller_block(s, controller)
    messages = messages_of(s.driver.messages)
    builder = DiagramBuilder()
    controller_plant = s.load_arm(controller=True)
    n = controller_plant.num_velocities()
    receiver = builder.AddSystem(messages.status_receiver(n))
    receiver.set_name("status_receiver")
    estimated = builder.AddSystem(Multiplexer([n, n]))
    estimated.set_name("estimated_state")
    builder.Connect(receiver.GetOutputPort("position_measured"), estimated.get_input_port(0))
    builder.Connect(receiver.GetOutputPort(messages.velocity_port), estimated.get_input_port(1))
    trajectory = builder.AddSystem(DesiredTrajectory(s.trajectory))
    law = builder.AddSystem(spec.make(s, block))
    builder.Connect(estimated.get_output_port(), law.GetInputPort("estimated_state"))
    builder.Connect(trajectory.get_desired_state_output_port(),
                    law.GetInputPort("desired_state"))
    if law.HasInputPort("desired_acceleration"):
        builder.Connect(trajectory.get_desired_acceleration_output_port(),
                        law.GetInputPort("desired_acceleration"))
    _, _, torque = add_torque_path(
        builder, law.GetOutputPort("control"), estimated.get_output_port(), controller_plant,
        control_is_acceleration=spec.control_is_acceleration,
        inertia_scale=s.controller_inertia_scale,
        gravity_feedforward=s.driver.controller_gravity(s.gravity_feedforward),
        desired_state=trajectory.get_desired_state_output_port(),
        damping_feedforward=s.damping_feedforward)
    sender = builder.AddSystem(messages.command_sender(n))
    sender.set_name("command_sender")
    builder.Connect(torque, sender.GetInputPort("torque"))
    builder.ExportInput(receiver.get_input_port(0), "status")
    if messages.commands_carry_time:
        builder.ExportInput(sender.GetInputPort("time"), "command_time")
    builder.ExportOutput(sender.get_output_port(0), "command")
    builder.ExportOutput(torque, "torque")
    builder.ExportOutput(law.GetOutputPort("control"), "control")
    builder.ExportOutput(trajectory.get_desired_state_output_port(), "desired_state")
    builder.ExportOutput(estimated.get_output_port(), "estimated_state")
    builder.ExportOutput(receiver.GetOutputPort("torque_measured"), "torque_measured")
    return DriveController(s, controller, builder.Build(), law, n, messages, controller_plant)
