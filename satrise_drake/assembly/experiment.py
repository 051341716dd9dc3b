"""A scenario's diagram: the arm, the controller, the sensors, the disturbance, wired by
``add_tracking_loop``; the controller's block a run uses; and what of a scenario a built
diagram takes from its Context."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import Context, Diagram, DiagramBuilder

from satrise_drake.assembly.loop import TrackingLoop, add_tracking_loop
from satrise_drake.assembly.registry import (
    DEFAULT_CONTROLLER,
    ControllerSpec,
    controller_spec,
    registered_controllers,
    registered_sensors,
)
from satrise_drake.assembly.scenario import Scenario, validate_scenario
from satrise_drake.systems.disturbance import DisturbanceTorque
from satrise_drake.systems.friction import JointFriction
from satrise_drake.systems.trajectory import DesiredTrajectory


@dataclass
class Experiment:
    """A built diagram of a (resolved) scenario and its tracking loop."""

    scenario: Scenario
    controller_name: str
    diagram: Diagram
    loop: TrackingLoop

    @property
    def spec(self) -> ControllerSpec:
        return controller_spec(self.controller_name)


def controller_block(scenario: Scenario, controller: str) -> tuple[Any, str]:
    """The block ``controller`` runs with on ``scenario`` and where it came from: the
    scenario's own (``"scenario"``), its spec's fair rule (``"fair rule"``) or the block's
    defaults (``"defaults"``); validated for the scenario's joints.

    Raises:
        ValueError: one line: the controller does not apply to the arm, or its block does
            not fit it (naming the field).
    """
    spec = controller_spec(controller)
    reason = spec.applies_to(scenario)
    if reason:
        raise ValueError(f"controller {controller!r} does not apply: {reason}")
    if spec.config_type is None:
        return None, "none"
    block, source = scenario.controllers.get(controller), "scenario"
    if block is None and spec.fair_config is not None:
        block, source = spec.fair_config(scenario), "fair rule"
    if block is None:
        block, source = spec.config_type(), "defaults"
    try:
        block.validate(scenario.num_joints)
    except ValueError as error:
        given = "" if source == "scenario" else f" ({source}: give the block)"
        raise ValueError(f"scenario 'controllers.{controller}'{given}: {error}") from None
    return block, source


def applicable_controllers(scenario: Scenario) -> tuple[list[str], dict[str, str]]:
    """The registered controllers that apply to ``scenario``'s arm, in table order, and
    those that do not with the reason."""
    names, left_out = [], {}
    for spec in registered_controllers():
        reason = spec.applies_to(scenario)
        if reason:
            left_out[spec.name] = reason
        else:
            names.append(spec.name)
    return names, left_out


def make_controller(scenario: Scenario, controller: str = DEFAULT_CONTROLLER):
    """The (not yet added) system of ``controller`` on ``scenario``, with the block it runs
    with (``controller_block``)."""
    block, _ = controller_block(scenario, controller)
    return controller_spec(controller).make(scenario, block)


def with_controller_block(scenario: Scenario, controller: str) -> Scenario:
    """``scenario`` (resolved) holding the block ``controller`` runs with
    (``controller_block``), so that a run's scenario says what it ran."""
    s = validate_scenario(scenario)
    block, _ = controller_block(s, controller)
    if block is not None:
        s.controllers[controller] = block
    return s


def build_experiment(scenario: Scenario, controller: str = DEFAULT_CONTROLLER, *,
                     break_at: str | None = None, log: bool = True) -> Experiment:
    """Builds the closed loop of ``scenario`` with the named (registered) controller.

    ``break_at`` (``"torque"``, ``"control"`` or ``"state"``) builds the same diagram with
    the loop broken there (``add_tracking_loop``); ``log=False`` leaves the loggers out.
    Either way the diagram's state is laid out as the closed loop's, so a Context of one
    sets the other.
    """
    scenario = with_controller_block(scenario, controller)
    spec = controller_spec(controller)
    builder = DiagramBuilder()
    plant = scenario.load_arm(builder)
    n = plant.num_velocities()
    if scenario.payload.mass_kg > 0 and not plant.HasBodyNamed(scenario.payload.link):
        raise ValueError(f"scenario 'payload.link': the model has no body named "
                         f"{scenario.payload.link!r}")
    controller_plant = scenario.load_arm(controller=True) if scenario.controller_model else None
    if controller_plant is not None and controller_plant.num_velocities() != n:
        raise ValueError(f"scenario 'controller_model' {scenario.controller_model!r} has "
                         f"{controller_plant.num_velocities()} joints, the model {n}")
    loop = add_tracking_loop(
        builder, plant, spec.make(scenario, scenario.controllers.get(controller)),
        trajectory=DesiredTrajectory(scenario.trajectory),
        torque_limits=scenario.torque_limits_nm,
        controller_plant=controller_plant,
        friction=JointFriction(scenario.friction, num_joints=n),
        control_is_acceleration=spec.control_is_acceleration,
        sensors=make_sensors(scenario),
        control_period_s=scenario.control_period_s,
        disturbance=make_disturbance(scenario),
        actuator_limits=list(scenario.actuator_limits_nm),
        inertia_scale=scenario.controller_inertia_scale,
        log_period_s=scenario.simulation.log_period_s if log else None,
        break_at=break_at,
        gravity_feedforward=scenario.gravity_feedforward,
        damping_feedforward=scenario.damping_feedforward,
    )
    return Experiment(scenario, controller, builder.Build(), loop)


def make_disturbance(scenario: Scenario) -> DisturbanceTorque | None:
    """The scenario's disturbance torque, or None."""
    config = scenario.disturbance
    if not config.any:
        return None
    return DisturbanceTorque(config.sine_amplitude_nm, config.sine_frequency_rad_s,
                             config.step_amplitude_nm, config.step_start_s,
                             config.step_duration_s, sine_phase_rad=config.sine_phase_rad,
                             num_joints=scenario.num_joints)


def make_sensors(scenario: Scenario) -> list:
    """The scenario's sensor chain, from the plant, in the registry's order."""
    return [spec.make(scenario.sensors[spec.name], scenario.num_joints,
                      scenario.control_period_s)
            for spec in registered_sensors() if spec.name in scenario.sensors]


# ----- what a built diagram takes from its Context --------------------------------------


def set_initial_state(plant, context: Context, scenario: Scenario) -> None:
    """Sets ``plant``'s positions and velocities in ``context`` (a root Context holding the
    plant's) to ``scenario``'s initial state."""
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, np.radians(scenario.initial_position_deg))
    plant.SetVelocities(plant_context, np.radians(scenario.initial_velocity_deg_s))


def _set_initial_state(experiment: Experiment, context: Context, scenario: Scenario) -> None:
    set_initial_state(experiment.loop.plant, context, scenario)


def _set_friction(experiment: Experiment, context: Context, scenario: Scenario) -> None:
    friction = experiment.loop.friction
    if friction is not None:
        friction.set_friction(friction.GetMyMutableContextFromRoot(context), scenario.friction)


def set_payload(plant, context: Context, scenario: Scenario) -> None:
    """A payload from the start, in ``plant``'s parameters in ``context``; one attached later
    is attached by the run at its time (``attach_payload``)."""
    if scenario.payload.mass_kg > 0 and scenario.payload.attach_time_s == 0.0:
        attach_payload(plant, context, scenario)


def _set_payload(experiment: Experiment, context: Context, scenario: Scenario) -> None:
    set_payload(experiment.loop.plant, context, scenario)


# The scenario fields a built diagram takes from its Context, each with what sets it there.
CONTEXT_SETTERS = {
    "initial_position_deg": _set_initial_state,
    "initial_velocity_deg_s": _set_initial_state,
    "friction": _set_friction,
    "payload": _set_payload,
}
# The scenario fields a run reads and the diagram does not: its name and its window.
RUN_FIELDS = ("name", "duration_s", "steady_state_from_s", "reference_scenario")
# Runs that differ only in these share a diagram (``structure_key``); any other difference
# needs a new build.
CONTEXT_FIELDS = RUN_FIELDS + tuple(CONTEXT_SETTERS)


def set_context(experiment: Experiment, context: Context, scenario: Scenario) -> None:
    """Sets in ``context`` (of ``experiment``'s diagram) everything of ``scenario`` that the
    diagram takes from its Context (``CONTEXT_SETTERS``)."""
    for setter in dict.fromkeys(CONTEXT_SETTERS.values()):
        setter(experiment, context, scenario)


def attach_payload(plant, context: Context, scenario: Scenario) -> None:
    """Adds ``scenario``'s payload (a point mass) to its link in the simulated ``plant``'s
    parameters in ``context`` (a root Context holding the plant's)."""
    payload = scenario.payload
    try:
        body = plant.GetBodyByName(payload.link)
    except RuntimeError:
        raise ValueError(f"scenario 'payload.link': no body named {payload.link!r}") from None
    plant_context = plant.GetMyMutableContextFromRoot(context)
    p = np.array([payload.distance_m, 0.0, 0.0])
    inertia = body.CalcSpatialInertiaInBodyFrame(plant_context)
    inertia += SpatialInertia(payload.mass_kg, p, UnitInertia.PointMass(p))
    body.SetSpatialInertiaInBodyFrame(plant_context, inertia)


def structure_key(scenario: Scenario, controller: str) -> str:
    """What fixes the diagram of ``scenario`` (resolved, with ``controller``'s block) with
    ``controller``: every field outside ``CONTEXT_FIELDS``, as text (equal keys: one diagram
    serves both)."""
    fields = {key: value for key, value in dataclasses.asdict(scenario).items()
              if key not in CONTEXT_FIELDS}
    # The other controllers' blocks do not enter this diagram.
    fields["controllers"] = {controller: fields["controllers"].get(controller)}
    return json.dumps({"controller": controller, "scenario": fields}, sort_keys=True, default=str)
