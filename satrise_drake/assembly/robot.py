"""The robot side of a driven run: a scenario's arm behind Drake's driver messages.

It stands in for a robot, so it knows nothing of the controller::

    IIWA_COMMAND --> CommandGuard --applied_torque--> plant <-- friction + disturbance
      (LCM)          (clamp, hold-off,                  |
                      fresh or stale)                   v
                                                 sensors (encoder, estimate)
                                                        |
    IIWA_STATUS <-- the driver's tick (runs.robot) <-- measured_state, commanded and
      (LCM)         encode_status, every period         applied torque

The diagram has no LCM publisher: a driver publishes at its clock's tick, so the run
(``runs.robot``) publishes the status of ``t_k`` when the wall clock reaches ``t_k`` and
only then computes the period to ``t_{k+1}``. At ``t_k`` the guard takes the newest command
(the answer to the status of ``t_{k-1}``, if it came in time) and holds it, clamped, until
``t_{k+1}``: a real arm's driver loop (the command of one cycle is applied at the next).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder

from satrise_drake.assembly.driver_messages import (
    DriverChannels,
    Inbox,
    decode_command,
    drain,
)
from satrise_drake.assembly.experiment import make_disturbance, make_sensors
from satrise_drake.assembly.loop import add_applied_forces, add_sensor_chain
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.systems.command_guard import CommandGuard
from satrise_drake.systems.friction import JointFriction

# Without a command for this many periods the robot applies zero torque.
HOLD_OFF_PERIODS = 5


@dataclass
class Robot:
    """The robot's diagram (outputs ``measured_state``, ``commanded_torque``,
    ``applied_torque``) and the systems a run reads."""

    diagram: Diagram
    plant: object
    guard: CommandGuard
    inbox: Inbox
    period_s: float

    def counts(self, context):
        return self.guard.counts(self.guard.GetMyContextFromRoot(context))


def build_robot(scenario: Scenario, lcm, *, channels: DriverChannels | None = None,
                hold_off_s: float | None = None, on_hold=None) -> Robot:
    """The robot of ``scenario`` (its plant, friction, disturbance and sensors; no
    controller; its initial state and payload are set in a Context by ``runs.robot``), its
    commands from ``lcm`` (a ``DrakeLcm``), every ``scenario.control_period_s``.

    Raises:
        ValueError: the scenario is continuous (a robot's driver has a period).
    """
    channels = channels or DriverChannels()
    period = scenario.control_period_s
    if period <= 0:
        raise ValueError("the robot needs a control period: set the scenario's "
                         "'control_period_s' (0.001 for 1 kHz)")
    builder = DiagramBuilder()
    plant = scenario.load_arm(builder)
    n = plant.num_velocities()
    inbox = Inbox(lcm, channels.command)

    def receive():
        drain(lcm)
        data = inbox.take()
        return decode_command(data) if data is not None else None

    guard = builder.AddSystem(CommandGuard(
        n, period, scenario.actuator_limits_nm,
        HOLD_OFF_PERIODS * period if hold_off_s is None else hold_off_s, receive,
        on_hold=on_hold))
    guard.set_name("command_guard")
    builder.Connect(guard.get_applied_torque_output_port(), plant.get_actuation_input_port())
    add_applied_forces(builder, plant, JointFriction(scenario.friction, num_joints=n),
                       make_disturbance(scenario))
    measured = add_sensor_chain(builder, plant.get_state_output_port(), make_sensors(scenario))
    builder.ExportOutput(measured, "measured_state")
    builder.ExportOutput(guard.get_commanded_torque_output_port(), "commanded_torque")
    builder.ExportOutput(guard.get_applied_torque_output_port(), "applied_torque")
    return Robot(builder.Build(), plant, guard, inbox, period)
