"""The builder helper: one place that knows how the tracking loop is wired."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder, LeafSystem, System
from pydrake.systems.primitives import (
    Adder,
    Gain,
    LogVectorOutput,
    MatrixGain,
    PassThrough,
    Saturation,
    VectorLogSink,
    ZeroOrderHold,
)

from satrise_drake.assembly.arm import joint_damping
from satrise_drake.systems.friction import JointFriction
from satrise_drake.systems.inertia_shaping import InertiaShaping
from satrise_drake.systems.per_joint import positive_limits
from satrise_drake.systems.trajectory import DesiredTrajectory


@dataclass
class TrackingLoop:
    """Handles to the systems that ``add_tracking_loop`` added and connected."""

    plant: MultibodyPlant
    trajectory: DesiredTrajectory
    controller: LeafSystem
    saturation: Saturation
    inertia_shaping: InertiaShaping | None = None
    friction: JointFriction | None = None
    # The sensor chain from the plant state to the controller's estimated_state, in order.
    sensors: list = field(default_factory=list)
    # The zero-order hold on the torque of a sampled loop.
    torque_hold: ZeroOrderHold | None = None
    # Drake's InverseDynamics in gravity-compensation mode: the feedforward g_hat(q) of a
    # torque controller (the inertia shaping adds it for an acceleration-level law).
    gravity_feedforward: InverseDynamics | None = None
    # Recorded signals by name: "state", "desired_state", "control", "torque" and every
    # other output of the controller under its port name ("signals", "theta_hat", ...).
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)
    # Where the loop is broken (``BREAK_POINTS``), or None for the closed loop.
    broken_at: str | None = None

    @property
    def num_joints(self) -> int:
        return self.plant.num_velocities()


# Where ``add_tracking_loop`` can break the loop: the plant's torque input (the loop input is
# the actuation, the loop output the Saturation's torque), the controller's output (the loop
# input feeds what follows the law: the inertia shaping, the hold, the Saturation; the loop
# output is the law's ``control``) or the measured state (the loop input feeds the sensors
# and the controller, the loop output is the plant's state).
BREAK_POINTS = ("torque", "control", "state")


def add_tracking_loop(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    controller: LeafSystem,
    *,
    trajectory: DesiredTrajectory,
    torque_limits,
    controller_plant: MultibodyPlant | None = None,
    friction: JointFriction | None = None,
    control_is_acceleration: bool = True,
    sensors=(),
    control_period_s: float = 0.0,
    disturbance: LeafSystem | None = None,
    actuator_limits=None,
    inertia_scale: float = 1.0,
    log_period_s: float | None = 1e-3,
    break_at: str | None = None,
    gravity_feedforward: bool = False,
    damping_feedforward: bool = False,
) -> TrackingLoop:
    """Adds the tracking loop around ``plant`` (already in ``builder``) and connects it.

    ``trajectory -> controller -> [tau = M_hat(q) u] -> Saturation -> plant``, with the
    plant's state fed back as ``estimated_state`` and, when given, ``friction`` on the
    plant's ``applied_generalized_force`` input::

        trajectory --desired_state--> controller --control--> InertiaShaping --(+)--> Saturation
                                          ^                     ^            ^         |
                                          +---- plant state ----+-- g_hat(q) (option)  v
                                                                     friction ----> plant

    Args:
        builder: the builder holding ``plant``.
        plant: a finalized continuous ``MultibodyPlant``, one actuator per joint.
        controller: a LeafSystem with ports ``estimated_state``, ``desired_state`` and
            ``control`` (not yet in the builder); a ``desired_acceleration`` input, if it
            has one, is fed from the trajectory.
        trajectory: the ``DesiredTrajectory`` source (not yet in the builder).
        torque_limits: ``|tau_i| <= torque_limits[i]`` [N m], applied by Drake's Saturation.
        controller_plant: the controller's model for ``M_hat(q)`` (footnote 9), for model
            mismatch; by default ``plant`` itself (the controller knows the inertia).
        friction: a ``JointFriction`` (not yet in the builder), or None.
        control_is_acceleration: True when ``control`` is an acceleration-level u (the
            saturated RISE law), so ``InertiaShaping`` is inserted; False for torque.
        sensors: systems with a ``state`` input and output and their getters
            (``EncoderQuantizer``, ``PositionNoise``, ``BackwardDifferenceVelocity``,
            ``PositionFreeze``, not yet in the builder),
            chained in order between the plant's state and the controller (and the inertia
            shaping), which then see measured, not true, states.
        control_period_s: 0 for a continuous loop; else the controller is expected to be
            sampled at this period and a ``ZeroOrderHold`` holds the torque between samples.
        disturbance: a source with a ``generalized_force`` output added to the friction on
            the plant (not yet in the builder), or None.
        actuator_limits: what the actuators deliver, for the Saturation block; default
            ``torque_limits`` (the limits the controllers were designed for).
        inertia_scale: model mismatch, ``M_hat = inertia_scale * M`` in ``InertiaShaping``.
        log_period_s: sample period of the loggers; None adds no loggers.
        gravity_feedforward: add ``g_hat(q)``, the torque that holds ``controller_plant``
            (or ``plant``) against its gravity at the measured ``q`` (scaled by
            ``inertia_scale``), to the controller's torque, before the hold and the
            Saturation: ``tau = M_hat(q) u + g_hat(q)`` (in ``InertiaShaping``), or ``u +
            g_hat(q)`` for a torque controller (Drake's ``InverseDynamics`` in
            ``kGravityCompensation`` mode).
        damping_feedforward: add ``D_hat q_d'``, the joint damping of ``controller_plant``
            (or ``plant``) on the desired velocity, to the controller's torque likewise.
        break_at: None for the closed loop; ``"torque"``, ``"control"`` or ``"state"``
            (``BREAK_POINTS``) for the loop broken there, with the diagram input ``loop_input`` and output
            ``loop_output`` on either side of the break (for linearisation: the loop closed
            is ``loop_input = loop_output``). The friction always sees the true state.

    Returns:
        A ``TrackingLoop`` with every system added.
    """
    _check_arguments(plant, controller, trajectory, friction, sensors, disturbance,
                     control_period_s, log_period_s)
    n = plant.num_velocities()
    limits = positive_limits("torque_limits", torque_limits, n)
    for port in ("estimated_state", "desired_state"):
        if not controller.HasInputPort(port):
            raise ValueError(f"controller {controller.get_name()!r} has no input port {port!r}")
        if controller.GetInputPort(port).size() != 2 * n:
            raise ValueError(f"controller's {port!r} is sized for "
                             f"{controller.GetInputPort(port).size() / 2:g} joints, the plant "
                             f"has {n}")
    if not controller.HasOutputPort("control"):
        raise ValueError(f"controller {controller.get_name()!r} has no output port 'control'")

    if break_at is not None and break_at not in BREAK_POINTS:
        raise ValueError(f"break_at must be one of {', '.join(BREAK_POINTS)}; got {break_at!r}")
    builder.AddSystem(trajectory)
    builder.AddSystem(controller)
    state = plant.get_state_output_port()
    measured = state
    if break_at == "state":
        measured = _loop_input(builder, 2 * n)
        builder.ExportOutput(state, "loop_output")
    measured = add_sensor_chain(builder, measured, sensors)
    builder.Connect(trajectory.GetOutputPort("desired_state"),
                    controller.GetInputPort("desired_state"))
    builder.Connect(measured, controller.GetInputPort("estimated_state"))
    if controller.HasInputPort("desired_acceleration"):
        builder.Connect(trajectory.GetOutputPort("desired_acceleration"),
                        controller.GetInputPort("desired_acceleration"))

    torque = controller.GetOutputPort("control")
    if break_at == "control":
        builder.ExportOutput(torque, "loop_output")
        torque = _loop_input(builder, n)
    shaping, feedforward, torque = add_torque_path(
        builder, torque, measured, controller_plant or plant,
        control_is_acceleration=control_is_acceleration, inertia_scale=inertia_scale,
        gravity_feedforward=gravity_feedforward,
        desired_state=trajectory.GetOutputPort("desired_state"),
        damping_feedforward=damping_feedforward)
    hold = None
    if control_period_s > 0:
        hold = builder.AddSystem(ZeroOrderHold(control_period_s, n))
        builder.Connect(torque, hold.get_input_port())
        torque = hold.get_output_port()
    actuator = (limits if actuator_limits is None
                else positive_limits("actuator_limits", actuator_limits, n))
    saturation = builder.AddSystem(Saturation(-actuator, actuator))
    builder.Connect(torque, saturation.get_input_port())
    plant_torque = saturation.get_output_port()
    if break_at == "torque":
        builder.ExportOutput(plant_torque, "loop_output")
        plant_torque = _loop_input(builder, n)
    builder.Connect(to_actuation(builder, plant, plant_torque), plant.get_actuation_input_port())

    add_applied_forces(builder, plant, friction, disturbance)

    loop = TrackingLoop(plant=plant, trajectory=trajectory, controller=controller,
                        saturation=saturation, inertia_shaping=shaping, friction=friction,
                        sensors=list(sensors), torque_hold=hold, broken_at=break_at,
                        gravity_feedforward=feedforward)
    if log_period_s is not None:
        ports = {
            "state": state,
            "estimated_state": measured,
            "desired_state": trajectory.GetOutputPort("desired_state"),
            "control": controller.GetOutputPort("control"),
            "torque": saturation.get_output_port(),
        }
        for i in range(controller.num_output_ports()):
            port = controller.get_output_port(i)
            if port.get_name() not in ports:
                ports[port.get_name()] = port  # "signals", "integral", "theta_hat", ...
        for name, port in ports.items():
            logger = LogVectorOutput(port, builder, log_period_s)
            logger.set_name(f"log_{name}")
            loop.loggers[name] = logger
    return loop


def add_sensor_chain(builder: DiagramBuilder, state, sensors):
    """Adds ``sensors`` (systems with a ``state`` input and output, not yet in the builder)
    chained in order from the ``state`` port; returns the last one's output port (``state``
    itself for none): the measured state."""
    measured = state
    for sensor in sensors:
        builder.AddSystem(sensor)
        builder.Connect(measured, sensor.get_state_input_port())
        measured = sensor.get_state_output_port()
    return measured


def add_applied_forces(builder: DiagramBuilder, plant, friction=None, disturbance=None,
                       limits=None) -> None:
    """Adds ``friction`` (a ``JointFriction`` fed the plant's true state), ``disturbance``
    (a source with a ``generalized_force`` output) and ``limits`` (``systems.joint_limits``,
    fed the true state), each may be None, and connects their sum (Drake's ``Adder`` when several)
    to the plant's applied generalized force. The same forces act on the simulated loop's arm
    and on the robot behind driver messages (``lab.robot_side``, which adds the limits)."""
    forces = []
    if friction is not None:
        builder.AddSystem(friction)
        builder.Connect(plant.get_state_output_port(), friction.get_state_input_port())
        forces.append(friction.get_generalized_force_output_port())
    if limits is not None:  # one input (the state), one output (the force)
        builder.AddSystem(limits)
        builder.Connect(plant.get_state_output_port(), limits.get_input_port())
        forces.append(limits.get_output_port())
    if disturbance is not None:
        builder.AddSystem(disturbance)
        forces.append(disturbance.GetOutputPort("generalized_force"))
    if len(forces) == 1:
        builder.Connect(forces[0], plant.get_applied_generalized_force_input_port())
    elif forces:
        total = builder.AddSystem(Adder(len(forces), plant.num_velocities()))
        for i, force in enumerate(forces):
            builder.Connect(force, total.get_input_port(i))
        builder.Connect(total.get_output_port(), plant.get_applied_generalized_force_input_port())


def add_torque_path(builder: DiagramBuilder, control, estimated_state, controller_plant, *,
                    control_is_acceleration: bool, inertia_scale: float = 1.0,
                    gravity_feedforward: bool = False, desired_state=None,
                    damping_feedforward: bool = False):
    """Adds what turns a controller's ``control`` output port into joint torques: ``tau =
    M_hat(q) u (+ g_hat(q))`` (``InertiaShaping``) for an acceleration-level law, ``u (+
    g_hat(q))`` for a torque controller (Drake's ``InverseDynamics`` in gravity-compensation
    mode and an ``Adder``), ``M_hat`` and ``g_hat`` those of ``controller_plant`` scaled by
    ``inertia_scale``, at the ``estimated_state`` port's ``q``; with ``damping_feedforward``
    also ``+ D_hat q_d'``, the joint damping of ``controller_plant`` on the ``desired_state``
    port's velocity (Drake's ``MatrixGain``). The same path serves the simulated loop and a
    controller that drives a robot (``lab.controller_side``).

    Returns:
        ``(shaping, feedforward, torque)``: the ``InertiaShaping`` (or None), the
        ``InverseDynamics`` of a torque controller's feedforward (or None), the torque port.
    """
    n = controller_plant.num_velocities()
    shaping = feedforward = None
    torque = control
    if control_is_acceleration:
        shaping = builder.AddSystem(InertiaShaping(controller_plant, inertia_scale,
                                                   gravity_feedforward=gravity_feedforward))
        builder.Connect(estimated_state, shaping.get_estimated_state_input_port())
        builder.Connect(torque, shaping.get_control_input_port())
        torque = shaping.get_generalized_force_output_port()
    elif gravity_feedforward:
        feedforward = builder.AddSystem(InverseDynamics(
            controller_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
        feedforward.set_name("gravity_feedforward")
        builder.Connect(estimated_state, feedforward.get_input_port_estimated_state())
        gravity = feedforward.get_output_port_generalized_force()
        if inertia_scale != 1.0:
            scale = builder.AddSystem(Gain(inertia_scale, n))
            builder.Connect(gravity, scale.get_input_port())
            gravity = scale.get_output_port()
        total = builder.AddSystem(Adder(2, n))
        builder.Connect(torque, total.get_input_port(0))
        builder.Connect(gravity, total.get_input_port(1))
        torque = total.get_output_port()
    damping = joint_damping(controller_plant)
    if damping_feedforward and np.any(damping):
        if desired_state is None:
            raise ValueError("the damping feedforward needs the desired state")
        gain = builder.AddSystem(MatrixGain(np.hstack([np.zeros((n, n)), np.diag(damping)])))
        gain.set_name("damping_feedforward")
        builder.Connect(desired_state, gain.get_input_port())
        total = builder.AddSystem(Adder(2, n))
        builder.Connect(torque, total.get_input_port(0))
        builder.Connect(gain.get_output_port(), total.get_input_port(1))
        torque = total.get_output_port()
    return shaping, feedforward, torque


def _check_arguments(plant, controller, trajectory, friction, sensors, disturbance,
                     control_period_s, log_period_s) -> None:
    """One line naming the first argument of ``add_tracking_loop`` that does not fit."""
    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"plant must be a finalized MultibodyPlant; got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError("plant must be finalized (plant.Finalize()) before the loop is added")
    n = plant.num_velocities()
    if not isinstance(controller, System):
        raise ValueError("controller must be a Drake system with ports estimated_state, "
                         f"desired_state and control; got {type(controller).__name__}")
    if not isinstance(trajectory, System) or not trajectory.HasOutputPort("desired_state"):
        raise ValueError("trajectory must be a Drake system with a desired_state output (a "
                         f"DesiredTrajectory); got {type(trajectory).__name__}")
    if trajectory.GetOutputPort("desired_state").size() != 2 * n:
        raise ValueError(f"trajectory has {trajectory.GetOutputPort('desired_state').size() / 2:g} "
                         f"joints, the plant {n}")
    for name, system, port, size in (
            ("friction", friction, "state", 2 * n),
            ("disturbance", disturbance, "generalized_force", n)):
        if system is None:
            continue
        has = (system.HasInputPort(port) if name == "friction" else system.HasOutputPort(port)) \
            if isinstance(system, System) else False
        if not has:
            raise ValueError(f"{name} must be a Drake system with a {port!r} port; got "
                             f"{type(system).__name__}")
        actual = (system.GetInputPort(port) if name == "friction"
                  else system.GetOutputPort(port)).size()
        if actual != size:
            raise ValueError(f"{name} is sized for {actual * n / size:g} joints, the plant "
                             f"has {n}")
    for index, sensor in enumerate(sensors):
        if not (isinstance(sensor, System) and sensor.HasInputPort("state")
                and sensor.HasOutputPort("state")):
            raise ValueError(f"sensor {index} must be a Drake system with a 'state' input and "
                             f"output; got {type(sensor).__name__}")
        if sensor.GetInputPort("state").size() != 2 * n:
            raise ValueError(f"sensor {index} is sized for "
                             f"{sensor.GetInputPort('state').size() / 2:g} joints, the plant "
                             f"has {n}")
    if not (isinstance(control_period_s, (int, float)) and math.isfinite(control_period_s)
            and control_period_s >= 0):
        raise ValueError(f"control_period_s must be >= 0 (0: continuous); got "
                         f"{control_period_s!r}")
    if log_period_s is not None and not (isinstance(log_period_s, (int, float))
                                         and math.isfinite(log_period_s) and log_period_s > 0):
        raise ValueError(f"log_period_s must be positive (or None: no loggers); got "
                         f"{log_period_s!r}")


def _loop_input(builder, size: int):
    """The diagram input ``loop_input`` (a ``PassThrough``), as an output port to connect."""
    tap = builder.AddSystem(PassThrough(size))
    tap.set_name("loop_input")
    builder.ExportInput(tap.get_input_port(), "loop_input")
    return tap.get_output_port()


def to_actuation(builder, plant, generalized_force_port):
    """The port that carries joint torques in the plant's actuator order."""
    actuation = plant.MakeActuationMatrix()  # generalized force = B u
    n = actuation.shape[0]
    if np.array_equal(actuation, np.eye(n)):
        return generalized_force_port
    if not (np.allclose(actuation @ actuation.T, np.eye(n)) and np.all(np.isin(actuation, (0, 1)))):
        raise ValueError("plant actuators must map one-to-one onto its joints")
    gain = builder.AddSystem(MatrixGain(actuation.T))
    builder.Connect(generalized_force_port, gain.get_input_port())
    return gain.get_output_port()
