"""simulate(scenario) -> Run: build the diagram once, integrate, record, summarise."""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Context, Diagram, DiagramBuilder

from satrise_drake.assembly.arm import load_arm
from satrise_drake.assembly.controllers import controller_spec
from satrise_drake.assembly.loop import TrackingLoop, add_tracking_loop
from satrise_drake.assembly.scenario import Scenario, SimulationConfig, validate_scenario
from satrise_drake.runs.metrics import rms, steady_state_mask
from satrise_drake.runs.run import Run, Summary
from satrise_drake.systems.disturbance import DisturbanceTorque
from satrise_drake.systems.friction import JointFriction
from satrise_drake.systems.saturated_rise import SaturatedRiseController
from satrise_drake.systems.sensors import (
    BackwardDifferenceVelocity,
    EncoderQuantizer,
    PositionFreeze,
    PositionNoise,
)
from satrise_drake.systems.trajectory import DesiredTrajectory

ProgressCallback = Callable[[float, float], None]


@dataclass
class Experiment:
    """A built diagram of a scenario and its tracking loop."""

    scenario: Scenario
    controller_name: str
    diagram: Diagram
    loop: TrackingLoop


def build_experiment(scenario: Scenario, controller: str = "saturated-rise") -> Experiment:
    """Builds the closed loop of ``scenario`` with the named controller."""
    validate_scenario(scenario)
    spec = controller_spec(controller)
    builder = DiagramBuilder()
    plant = load_arm(scenario.model, builder)
    n = plant.num_velocities()
    if n != len(scenario.initial_position_deg):
        raise ValueError(f"scenario 'initial_position_deg' has {len(scenario.initial_position_deg)} "
                         f"entries, the model {scenario.model!r} has {n} joints")
    if scenario.payload.mass_kg > 0 and not plant.HasBodyNamed(scenario.payload.link):
        raise ValueError(f"scenario 'payload.link': the model has no body named "
                         f"{scenario.payload.link!r}")
    controller_plant = load_arm(scenario.controller_model) if scenario.controller_model else None
    sensors = make_sensors(scenario, n)
    loop = add_tracking_loop(
        builder, plant, spec.make(scenario),
        trajectory=DesiredTrajectory(scenario.trajectory),
        torque_limits=scenario.torque_limits_nm,
        controller_plant=controller_plant,
        friction=JointFriction(scenario.friction),
        control_is_acceleration=spec.control_is_acceleration,
        sensors=sensors,
        control_period_s=scenario.control_period_s,
        disturbance=make_disturbance(scenario),
        actuator_limits=list(scenario.actuator_limits_nm),
        inertia_scale=scenario.controller_inertia_scale,
        log_period_s=scenario.simulation.log_period_s,
    )
    return Experiment(scenario, controller, builder.Build(), loop)


def make_disturbance(scenario: Scenario) -> DisturbanceTorque | None:
    config = scenario.disturbance
    if not config.any:
        return None
    n = len(scenario.initial_position_deg)
    zeros = [0.0] * n
    return DisturbanceTorque(config.sine_amplitude_nm or zeros, config.sine_frequency_rad_s or zeros,
                             config.step_amplitude_nm or zeros, config.step_start_s,
                             config.step_duration_s)


def make_sensors(scenario: Scenario, n: int) -> list:
    """The scenario's sensor chain: a position fault, noise, encoder counts, then velocity
    estimation."""
    config, period = scenario.sensors, scenario.control_period_s
    sensors = []
    fault = scenario.sensor_fault
    if fault.position_freeze_duration_s > 0:
        sensors.append(PositionFreeze(n, fault.position_freeze_start_s,
                                      fault.position_freeze_duration_s, period or 1e-3))
    if config.position_noise_std_rad:
        sensors.append(PositionNoise(n, config.position_noise_std_rad, period,
                                     seed=int(config.noise_seed)))
    if config.encoder_counts_per_rev:
        sensors.append(EncoderQuantizer(n, config.encoder_counts_per_rev))
    if config.backward_difference_velocity:
        sensors.append(BackwardDifferenceVelocity(
            n, period, cutoff_hz=config.velocity_filter_cutoff_hz or None,
            damping=config.velocity_filter_damping))
    return sensors


def configure_simulator(simulator: Simulator, config: SimulationConfig | None = None) -> Simulator:
    """Sets ``simulator``'s integrator from ``config`` (default ``SimulationConfig()``), with
    what witness isolation needs: the accuracy in the Context, and the switch resolution as
    the integrator's requested minimum step (reached without throwing). Drake isolates a
    witness to ``max(minimum step, 0.01 * accuracy * 1 s)``. Returns ``simulator``."""
    config = config or SimulationConfig()
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme=config.integrator, max_step_size=config.max_step_s,
        accuracy=config.accuracy, use_error_control=True), simulator)
    integrator = simulator.get_mutable_integrator()
    integrator.set_requested_minimum_step_size(config.switch_resolution_s)
    integrator.set_throw_on_minimum_step_size_violation(False)
    simulator.get_mutable_context().SetAccuracy(config.accuracy)
    return simulator


def make_simulator(experiment: Experiment) -> Simulator:
    """A Simulator on a new default Context of ``experiment``'s diagram, set to its scenario's
    integration settings, friction coefficients and initial state."""
    scenario = experiment.scenario
    simulator = configure_simulator(Simulator(experiment.diagram), scenario.simulation)
    context = simulator.get_mutable_context()
    friction = experiment.loop.friction
    if friction is not None:
        friction.set_friction(friction.GetMyMutableContextFromRoot(context), scenario.friction)
    plant = experiment.loop.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, np.radians(scenario.initial_position_deg))
    plant.SetVelocities(plant_context, np.radians(scenario.initial_velocity_deg_s))
    return simulator


# Scenario fields a built diagram takes from its Context: runs that differ only in these
# share a diagram (``Runner``); any other difference needs a new build.
CONTEXT_FIELDS = ("name", "duration_s", "steady_state_from_s", "initial_position_deg",
                  "initial_velocity_deg_s", "friction", "payload", "reference_scenario")


def structure_key(scenario: Scenario, controller: str) -> str:
    """What fixes the diagram of ``scenario`` with ``controller``: every field outside
    ``CONTEXT_FIELDS``, as text (equal keys: one diagram serves both)."""
    fields = {key: value for key, value in dataclasses.asdict(scenario).items()
              if key not in CONTEXT_FIELDS}
    return json.dumps({"controller": controller, "scenario": fields}, sort_keys=True, default=str)


class Runner:
    """One built experiment, reused for many runs.

    Each ``run`` starts a new Simulator on a new default Context of the diagram (so nothing
    of an earlier run's integrator, loggers or state carries over) and sets there what the
    run's scenario changes: the initial state, the friction coefficients (a parameter of
    ``JointFriction``) and the payload. Building a diagram costs far more than a Context,
    and pydrake does not give all of a diagram's memory back, so a sweep keeps one
    ``Runner`` per structure (``structure_key``).
    """

    def __init__(self, scenario: Scenario, controller: str = "saturated-rise"):
        self.controller = controller
        self.key = structure_key(scenario, controller)
        self.experiment = build_experiment(scenario, controller)

    def accepts(self, scenario: Scenario) -> bool:
        """Whether ``scenario`` differs from this runner's only in ``CONTEXT_FIELDS``."""
        return structure_key(scenario, self.controller) == self.key

    def run(self, scenario: Scenario, *, duration_s: float | None = None,
            progress: ProgressCallback | None = None, chunk_s: float = 0.25) -> Run:
        """Simulates ``scenario`` (see ``simulate``) on this runner's diagram."""
        duration = scenario.duration_s if duration_s is None else float(duration_s)
        if not math.isfinite(duration) or duration <= 0:
            raise ValueError(f"duration must be positive; got {duration_s}")
        if not self.accepts(scenario):
            raise ValueError("this Runner's diagram does not fit the scenario (it differs in "
                             "more than initial state, friction and payload)")
        validate_scenario(scenario)
        experiment = dataclasses.replace(self.experiment, scenario=scenario)
        simulator = make_simulator(experiment)
        context = simulator.get_mutable_context()
        payload = scenario.payload
        attach_at = payload.attach_time_s if payload.mass_kg > 0 else math.inf
        if attach_at == 0.0:
            attach_payload(experiment, context)
        pending = 0.0 < attach_at < duration
        wall_start = time.perf_counter()
        simulator.Initialize()
        failure = None
        t = 0.0
        while t < duration - 1e-12 and failure is None:
            t = min(t + chunk_s, duration)
            if pending and attach_at <= t:
                pending = False
                failure = _advance(simulator, attach_at)
                if failure:
                    break
                attach_payload(experiment, context)  # a parameter change between steps
            failure = _advance(simulator, t) or _non_finite(experiment, context)
            if progress is not None:
                progress(context.get_time(), duration)
        wall = time.perf_counter() - wall_start
        return _collect(experiment, simulator, duration, wall, failure)


def simulate(
    scenario: Scenario,
    controller: str = "saturated-rise",
    *,
    duration_s: float | None = None,
    progress: ProgressCallback | None = None,
    chunk_s: float = 0.25,
) -> Run:
    """Simulates ``scenario`` with the named controller and returns the recorded ``Run``.

    The run stops early, with ``summary.all_finite`` False and ``run.failure`` saying when
    and which signal, if the state goes non-finite or the integrator fails.

    Args:
        scenario: a scenario (see ``load_scenario``).
        controller: a name from the controller registry.
        duration_s: overrides ``scenario.duration_s``.
        progress: called as ``progress(t, duration)`` after each chunk of ``chunk_s``.
    """
    if duration_s is not None and not (math.isfinite(float(duration_s)) and duration_s > 0):
        raise ValueError(f"duration must be positive; got {duration_s}")
    return Runner(scenario, controller).run(scenario, duration_s=duration_s, progress=progress,
                                            chunk_s=chunk_s)


def _advance(simulator: Simulator, t: float) -> str | None:
    """Advances to ``t``; the integrator's failure as one line, or None."""
    try:
        simulator.AdvanceTo(t)
    except RuntimeError as error:
        return (f"integration failed at t = {simulator.get_context().get_time():.6g} s: "
                f"{str(error).strip().splitlines()[0]}")
    return None


def attach_payload(experiment: Experiment, context: Context) -> None:
    """Adds the scenario's payload (a point mass) to its link in the simulated plant."""
    payload = experiment.scenario.payload
    plant = experiment.loop.plant
    try:
        body = plant.GetBodyByName(payload.link)
    except RuntimeError:
        raise ValueError(f"scenario 'payload.link': no body named {payload.link!r}") from None
    plant_context = plant.GetMyMutableContextFromRoot(context)
    p = np.array([payload.distance_m, 0.0, 0.0])
    inertia = body.CalcSpatialInertiaInBodyFrame(plant_context)
    inertia += SpatialInertia(payload.mass_kg, p, UnitInertia.PointMass(p))
    body.SetSpatialInertiaInBodyFrame(plant_context, inertia)


def _non_finite(experiment: Experiment, context: Context) -> str | None:
    """Names the first non-finite state of the diagram, or None."""
    loop = experiment.loop
    states = {
        loop.plant: loop.plant.GetPositionsAndVelocities(loop.plant.GetMyContextFromRoot(context)),
        loop.controller: loop.controller.law_state(loop.controller.GetMyContextFromRoot(context)),
    }
    for system, x in states.items():
        if not np.all(np.isfinite(x)):
            index = int(np.flatnonzero(~np.isfinite(x))[0])
            return (f"state {index} of {system.get_name()} became non-finite by "
                    f"t = {context.get_time():.6g} s")
    return None


def _collect(experiment: Experiment, simulator: Simulator, duration: float, wall: float,
             failure: str | None) -> Run:
    scenario = experiment.scenario
    loop = experiment.loop
    context = simulator.get_context()
    n = loop.plant.num_velocities()
    logs = {name: logger.FindLog(context) for name, logger in loop.loggers.items()}
    # Copies: the logs live in this run's Context, which goes when the Simulator does.
    t = logs["state"].sample_times().copy()
    state = logs["state"].data().T.copy()
    desired = logs["desired_state"].data().T.copy()
    arrays = {
        "q": state[:, :n], "qdot": state[:, n:],
        "q_desired": desired[:, :n], "qdot_desired": desired[:, n:],
        "e1": desired[:, :n] - state[:, :n],
        "u": logs["control"].data().T.copy(),
        "tau": logs["torque"].data().T.copy(),
    }
    for name, log in logs.items():
        if name == "signals":  # saturated RISE: [e1, e2, Tanh(e_f), Tanh(v)]
            signals = log.data().T.copy()
            arrays.update(e2=signals[:, n:2 * n], tanh_e_f=signals[:, 2 * n:3 * n],
                          tanh_v=signals[:, 3 * n:])
        elif name == "estimated_state":
            arrays["q_measured"] = log.data().T.copy()[:, :n]
            arrays["qdot_measured"] = log.data().T.copy()[:, n:]
        elif name not in ("state", "desired_state", "control", "torque"):
            arrays[name] = log.data().T.copy()  # other controller outputs, by port name
    all_finite = failure is None and all(np.all(np.isfinite(a)) for a in arrays.values())
    if failure is None and not all_finite:
        failure = "a recorded signal became non-finite"

    e1_deg = np.degrees(arrays["e1"])
    tau = arrays["tau"]
    end_time = float(t[-1]) if t.size else 0.0
    try:
        mask = steady_state_mask(t, scenario.steady_state_from_s)
        rms_error = rms(e1_deg[mask], axis=0)
        rms_torque = rms(tau[mask], axis=0)
    except ValueError:
        rms_error = rms_torque = np.full(n, np.nan)
    controller = loop.controller
    switches = (controller.switch_counts(controller.GetMyContextFromRoot(context)).tolist()
                if isinstance(controller, SaturatedRiseController) else None)
    integrator = simulator.get_integrator()
    summary = Summary(
        controller=experiment.controller_name,
        scenario=scenario.name,
        duration_s=end_time,
        steady_state_from_s=scenario.steady_state_from_s,
        rms_error_deg=_floats(rms_error),
        rms_torque_nm=_floats(rms_torque),
        max_abs_torque_nm=_floats(np.max(np.abs(tau), axis=0)),
        final_abs_error_deg=_floats(np.abs(e1_deg[-1])),
        sign_switch_events=switches,
        wall_time_s=wall,
        real_time_factor=end_time / wall if wall > 0 else math.inf,
        all_finite=bool(all_finite),
    )
    stats = {
        "requested_duration_s": duration,
        "integrator_steps": integrator.get_num_steps_taken(),
        "derivative_evaluations": integrator.get_num_derivative_evaluations(),
        "step_size_rejections": integrator.get_num_step_shrinkages_from_error_control(),
        "smallest_step_s": integrator.get_smallest_adapted_step_size_taken(),
        "largest_step_s": integrator.get_largest_step_size_taken(),
    }
    return Run(summary=summary, t=t, arrays=arrays, stats=stats, failure=failure)


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values).reshape(-1)]
