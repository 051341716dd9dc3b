"""The robot side: a scenario's arm behind its driver's messages, built from Drake's driver
systems, standing in for a robot (it knows nothing of the controller).

.. code-block:: text

    command --> IiwaCommandReceiver --torque, time--> CommandGuard --applied_torque--> B^T --> plant
    (a checked     (torque_only)                      ^  ^   (hold-off, clamp at     |  ^ friction,
     datagram,                    commands (count) ---+  |    the actuators' limits) |  | disturbance,
     lab.messages)          gravity compensation --------+                           |  | joint limits
                            (InverseDynamics, the driver's) <-- plant state <--------+
                                                                                      v
    status <-- IiwaStatusSender <-- measured state (sensors), commanded and applied torque

With ``driver.messages: panda`` the receiver and sender are Drake's ``PandaCommandReceiver``
(torque mode) and ``PandaStatusSender``. The driver's gravity compensation is there when the
scenario's ``driver.gravity_compensation`` says so (as Drake's ``SimIiwaDriver`` in
torque-only mode has it): its model is the robot's arm without the payload, as a real
driver's model is the arm's. The torque reaches the actuators through ``B^T``
(``assembly.loop.to_actuation``), as in ``simulate``; the joints stop at their position
limits (``systems.joint_limits``), as Drake's discrete plant stops them.

The diagram has no LCM system: a driver publishes at its clock's tick, so the run
(``lab.robot``) publishes the status of ``t_k`` when the wall clock reaches ``t_k``, hands
the newest checked command to ``command`` and only then computes the period to ``t_{k+1}``:
at ``t_k`` the guard takes the newest command (the answer to the status of ``t_{k-1}``, if it
came in time) and holds it until ``t_{k+1}``, a real arm's driver loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from satrise_drake.assembly.driver import check_driven
from satrise_drake.assembly.experiment import make_disturbance, make_sensors
from satrise_drake.assembly.loop import add_applied_forces, add_sensor_chain, to_actuation
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.lab.guard import CommandGuard
from satrise_drake.lab.messages import Messages, messages_of
from satrise_drake.systems.friction import JointFriction
from satrise_drake.systems.joint_limits import joint_limits_of

# A joint limit's penalty stop has the natural period of this many robot periods.
LIMIT_PERIODS = 10


@dataclass
class Robot:
    """The robot's diagram and the systems a run reads. Inputs ``command`` (a checked
    command, as the receiver's C++ value) and ``commands`` (how many have passed the gate);
    outputs ``status`` (the sender's message), ``measured_state``, ``commanded_torque``,
    ``applied_torque``."""

    diagram: Diagram
    plant: object
    guard: CommandGuard
    messages: Messages
    period_s: float
    # The driver's model of the arm for its gravity compensation (None: none); Drake's
    # InverseDynamics keeps only a pointer to it.
    driver_plant: object = None

    @property
    def num_joints(self) -> int:
        return self.plant.num_velocities()

    def counts(self, context):
        return self.guard.counts(self.guard.GetMyContextFromRoot(context))

    def guard_state(self, context):
        return self.guard.guard_state(self.guard.GetMyContextFromRoot(context))


def build_robot(scenario: Scenario, *, hold_off_s: float | None = None) -> Robot:
    """The robot of ``scenario`` (its plant, friction, disturbance, sensors and joint
    limits; no controller; its initial state and payload are set in a Context by
    ``lab.robot``) behind the driver of ``scenario.driver``, a tick every status period.

    Raises:
        ValueError: the scenario is continuous (a robot's driver has a period).
    """
    driver = scenario.driver
    period = check_driven(driver, scenario.control_period_s)
    messages = messages_of(driver.messages)
    builder = DiagramBuilder()
    plant = scenario.load_arm(builder)
    n = plant.num_velocities()
    receiver = builder.AddSystem(messages.command_receiver(n))
    receiver.set_name("command_receiver")
    guard = builder.AddSystem(CommandGuard(
        n, period, scenario.actuator_limits_nm,
        driver.hold_off_periods * period if hold_off_s is None else hold_off_s))
    guard.set_name("command_guard")
    builder.Connect(receiver.GetOutputPort("torque"), guard.GetInputPort("torque"))
    if messages.commands_carry_time:
        builder.Connect(receiver.GetOutputPort("time"), guard.GetInputPort("time"))
    driver_plant = scenario.load_arm() if driver.gravity_compensation else None
    if driver_plant is not None:
        gravity = builder.AddSystem(InverseDynamics(
            driver_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
        gravity.set_name("gravity_compensation")
        builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
        builder.Connect(gravity.get_output_port_generalized_force(),
                        guard.GetInputPort("gravity"))
    builder.Connect(to_actuation(builder, plant, guard.get_applied_torque_output_port()),
                    plant.get_actuation_input_port())
    limits = joint_limits_of(plant, _home_context(plant, scenario), LIMIT_PERIODS * period)
    add_applied_forces(builder, plant, JointFriction(scenario.friction, num_joints=n),
                       make_disturbance(scenario), limits)
    measured = add_sensor_chain(builder, plant.get_state_output_port(), make_sensors(scenario))
    split = builder.AddSystem(Demultiplexer([n, n]))
    builder.Connect(measured, split.get_input_port())
    sender = builder.AddSystem(messages.status_sender(n))
    sender.set_name("status_sender")
    position, velocity = split.get_output_port(0), split.get_output_port(1)
    commanded, applied = guard.get_commanded_torque_output_port(), guard.get_applied_torque_output_port()
    # A torque-mode robot has no position command: the measured one is reported (as Drake's
    # SimIiwaDriver reports it in torque-only mode).
    wiring = {"position_commanded": position, "position_measured": position,
              "torque_commanded": commanded, "torque_measured": applied}
    if messages.name == "iiwa":
        wiring["velocity_estimated"] = velocity
    else:
        wiring.update(velocity_commanded=velocity, velocity_measured=velocity)
    for name, port in wiring.items():
        builder.Connect(port, sender.GetInputPort(name))
    builder.ExportInput(receiver.get_input_port(0), "command")
    builder.ExportInput(guard.GetInputPort("commands"), "commands")
    if messages.name == "iiwa":
        # The run gives the status's time (Drake's sender stamps int(time 1e6), which makes
        # 2999 us of a tick at 3 ms): t + 0.5 us stamps the tick's own microsecond.
        builder.ExportInput(sender.GetInputPort("time_measured"), "time_measured")
    builder.ExportOutput(sender.get_output_port(0), "status")
    builder.ExportOutput(measured, "measured_state")
    builder.ExportOutput(commanded, "commanded_torque")
    builder.ExportOutput(applied, "applied_torque")
    return Robot(builder.Build(), plant, guard, messages, period, driver_plant)


def _home_context(plant, scenario: Scenario):
    """The plant's Context at the scenario's initial pose (each joint's inertia there)."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.radians(scenario.initial_position_deg))
    return context
