"""The controller side of a driven run: a registered controller in its sampled form, with
the same torque path as in simulation, and no plant.

.. code-block:: text

    estimated_state --+--> controller (sampled) --control--> [tau = M_hat(q) u (+ g_hat)] --> torque
    (from a status)   |        ^                                     ^
                      |   DesiredTrajectory --desired_state          |
                      +----------------------------------------------+

The run (``runs.drive``) fixes ``estimated_state`` from each status and advances this
diagram to the status's time: the law samples there, as it does in ``simulate``.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PassThrough

from satrise_drake.assembly.experiment import controller_block, with_controller_block
from satrise_drake.assembly.loop import add_torque_path
from satrise_drake.assembly.registry import controller_spec
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.systems.trajectory import DesiredTrajectory


@dataclass
class DriveController:
    """The controller side's diagram (input ``estimated_state``; outputs ``torque``,
    ``control``, ``desired_state``) and its parts."""

    scenario: Scenario
    controller_name: str
    diagram: Diagram
    law: object
    num_joints: int
    # The controller's model (M_hat, g_hat): Drake's InverseDynamics keeps only a pointer.
    controller_plant: object

    @property
    def period_s(self) -> float:
        return self.scenario.control_period_s


def build_drive_controller(scenario: Scenario, controller: str) -> DriveController:
    """The controller side of ``scenario`` with the registered ``controller``.

    Raises:
        ValueError: the scenario is continuous, or the controller does not apply.
    """
    if scenario.control_period_s <= 0:
        raise ValueError("driving a robot needs a control period: set the scenario's "
                         "'control_period_s' (0.001 for 1 kHz)")
    s = with_controller_block(scenario, controller)
    spec = controller_spec(controller)
    block, _ = controller_block(s, controller)
    builder = DiagramBuilder()
    controller_plant = s.load_arm(controller=True)
    n = controller_plant.num_velocities()
    estimated = builder.AddSystem(PassThrough(2 * n))
    estimated.set_name("estimated_state")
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
        inertia_scale=s.controller_inertia_scale, gravity_feedforward=s.gravity_feedforward,
        desired_state=trajectory.get_desired_state_output_port(),
        damping_feedforward=s.damping_feedforward)
    builder.ExportInput(estimated.get_input_port(), "estimated_state")
    builder.ExportOutput(torque, "torque")
    builder.ExportOutput(law.GetOutputPort("control"), "control")
    builder.ExportOutput(trajectory.get_desired_state_output_port(), "desired_state")
    return DriveController(s, controller, builder.Build(), law, n, controller_plant)
