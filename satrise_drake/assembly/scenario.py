"""Scenarios: one closed-loop experiment as dataclasses, read from YAML
(``assembly.yaml_files``, Drake's ``yaml_load_typed``) and resolved for the model's joints.

A scenario states only what it runs. Its controllers' and sensors' blocks are mappings from
registered names to the spec's own dataclass (``controllers: {saturated-rise: {...}}``,
``sensors: {encoder: {...}}``); a block left out is a controller that does not run here (or
runs with its spec's fair rule) or a sensor that is not there. Per-joint fields follow the
model's joint count: an empty initial position is the desired trajectory's start, an empty
velocity zero, an omitted friction none; a field without a meaning for another arm (the
paper's two-joint trajectory, torque limits and gains) must then be given, and is refused
with one line naming it.
"""


import copy
import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from satrise_drake.assembly.arm import ModelOptions, load_arm, model_facts, models_dir
from satrise_drake.assembly.driver import DriverConfig, check_driver
from satrise_drake.assembly.limits import LIMITS, check_duration
from satrise_drake.assembly.registry import (
    controller_names,
    controller_spec,
    sensor_names,
    sensor_spec,
)
from satrise_drake.assembly.waypoints import read_waypoints
from satrise_drake.assembly.yaml_files import describe, load_typed, read_yaml_file
from satrise_drake.systems.disturbance import disturbance_arrays
from satrise_drake.systems.friction import FrictionParams
from satrise_drake.systems.per_joint import positive_limits
from satrise_drake.systems.trajectory import (
    DesiredTrajectory,
    TrajectoryParams,
    first_limit_crossed,
)

DEFAULT_SCENARIO = "paper-experiment"
# A payload is a point on its link: farther than this from the link's frame it is not.
MAX_PAYLOAD_DISTANCE_M = 10.0
# The mappings of blocks, by registered name, and the registry each draws from.
BLOCK_FIELDS = {"controllers": controller_spec, "sensors": sensor_spec}


def _default_simulator() -> SimulatorConfig:
    return SimulatorConfig(integration_scheme="runge_kutta3", max_step_size=2e-3,
                           accuracy=1e-4, use_error_control=True)


@dataclass
class SimulationConfig:
    """Integration settings: Drake's own ``SimulatorConfig``, and what the witness isolation
    and the logging add to it."""

    # Drake's simulator settings: integration_scheme, max_step_size [s], accuracy (also set
    # in the Context, which Drake needs to isolate witnesses), use_error_control,
    # target_realtime_rate, publish_every_time_step.
    simulator: SimulatorConfig = field(default_factory=_default_simulator)
    # Time resolution of switch isolation [s]: a zero crossing of e2_i is located to within
    # this window (the integrator's requested minimum step; Drake's window is
    # max(this, 0.01 * accuracy * 1 s)).
    switch_resolution_s: float = 1e-4
    # Sample period of the recorded signals [s].
    log_period_s: float = 1e-3
    # An arm whose viscous terms are too fast for an explicit scheme at its least step (a
    # light wrist's joint damping): "auto" integrates it with an implicit scheme
    # (``runs.integration``), "as-given" refuses it before the run.
    stiffness: str = "auto"

    def _simulator_fields(self) -> dict:
        return {f.name: getattr(self.simulator, f.name) for f in SimulatorConfig.__fields__}

    def __eq__(self, other) -> bool:
        # pydrake's SimulatorConfig compares by identity: compare its fields.
        return (isinstance(other, SimulationConfig)
                and self._simulator_fields() == other._simulator_fields()
                and (self.switch_resolution_s, self.log_period_s, self.stiffness)
                == (other.switch_resolution_s, other.log_period_s, other.stiffness))

    def __reduce__(self):
        # pydrake's SimulatorConfig does not pickle (a scenario crosses to Dask workers by
        # pickle): carry its fields instead.
        return (_simulation_config, (self._simulator_fields(), self.switch_resolution_s,
                                     self.log_period_s, self.stiffness))


# What ``SimulationConfig.stiffness`` takes.
STIFFNESS_CHOICES = ("auto", "as-given")


def _simulation_config(simulator: dict, switch_resolution_s: float, log_period_s: float,
                       stiffness: str = "auto") -> SimulationConfig:
    return SimulationConfig(SimulatorConfig(**simulator), switch_resolution_s, log_period_s,
                            stiffness)


@dataclass
class DisturbanceConfig:
    """An additive disturbance torque on the simulated arm (the controllers do not see it)."""

    # Sine amplitude per joint [N m]; empty = no sine.
    sine_amplitude_nm: list[float] = field(default_factory=list)
    # Sine frequency per joint [rad/s].
    sine_frequency_rad_s: list[float] = field(default_factory=list)
    # Sine phase per joint [rad]: A sin(w t + phi) (pi/2 for a cosine); empty = zero phase.
    sine_phase_rad: list[float] = field(default_factory=list)
    # Step (or pulse) amplitude per joint [N m]; empty = none.
    step_amplitude_nm: list[float] = field(default_factory=list)
    # When the step starts [s].
    step_start_s: float = 0.0
    # How long it lasts [s]; .inf for a step.
    step_duration_s: float = math.inf

    @property
    def any(self) -> bool:
        return bool(self.sine_amplitude_nm or self.step_amplitude_nm)


@dataclass
class PayloadConfig:
    """A point mass added to a link of the simulated arm (not to the controller's model)."""

    # Its mass [kg]; 0 = none.
    mass_kg: float = 0.0
    # The link it is fixed to.
    link: str = "link2"
    # Its position along that link's x axis [m] (link 2's tip is at 0.35 m).
    distance_m: float = 0.35
    # When it is attached [s]; 0 = from the start.
    attach_time_s: float = 0.0


@dataclass
class Scenario:
    """One closed-loop experiment: arm, trajectory, friction, limits, controllers, sensors,
    timing (see the module docstring for what a field left out means)."""

    # Name reported in summaries.
    name: str = DEFAULT_SCENARIO
    # The simulated arm (URDF; relative paths are looked up next to the scenario file, then
    # in the shipped models folder).
    model: str = "two_link_arm.urdf"
    # How the model (and the controller's) is loaded: packages, base weld, locked joints...
    model_options: ModelOptions = field(default_factory=ModelOptions)
    # The controller's model for M_hat(q) (footnote 9); empty means the simulated arm.
    controller_model: str = ""
    # Simulated time [s].
    duration_s: float = 30.0
    # Steady-state metrics are taken over t >= this [s].
    steady_state_from_s: float = 10.0
    # q(0) per joint [deg]; empty: the desired trajectory's start, q_d(0).
    initial_position_deg: list[float] = field(default_factory=list)
    # q'(0) per joint [deg/s]; empty: at rest.
    initial_velocity_deg_s: list[float] = field(default_factory=list)
    # Desired trajectory (section VI's form or waypoints); left out: the arm held at its
    # home (a field of the sine left out follows the joint count: no offset, no amplitude).
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams.hold)
    # The trajectory's home is the initial position (the shape starts from the arm's pose).
    trajectory_from_initial_position: bool = False
    # A CSV or YAML file of waypoints (``assembly.waypoints``); when given, its times and
    # positions replace the trajectory's (relative: beside the scenario file).
    waypoints_file: str = ""
    # Torque limits |tau_i| <= torque_limits_nm[i] [N m] (Drake Saturation); empty: the
    # model's actuator effort limits (the description's <limit effort>).
    torque_limits_nm: list[float] = field(default_factory=list)
    # Gravity feedforward from the controller's model, tau = M_hat(q) u + g_hat(q) for the
    # acceleration-level law and tau = u + g_hat(q) for a torque controller (every
    # controller alike); the simulated arm keeps the gravity its description implies.
    gravity_feedforward: bool = False
    # Damping feedforward from the controller's model on the desired velocity, D_hat q_d'
    # (the description's joint damping), added to every controller's torque alike: the law
    # then need not push the desired motion through the damping (its acceleration bound
    # gamma1 need not cover M^-1 D q_d', which on a light, damped wrist is thousands of
    # rad/s^2), and the torque bound gains D_hat max |q_d'|.
    damping_feedforward: bool = False
    # Joint friction of the simulated arm (the controller does not know it); left out: none.
    friction: FrictionParams = field(default_factory=FrictionParams.none)
    # The controllers' blocks by registered name (each its spec's dataclass); a controller
    # whose block is left out runs with its spec's fair rule, or not at all.
    controllers: dict[str, Any] = field(default_factory=dict)
    # Control period [s]: 0 = continuous controllers; else every controller runs sampled
    # (trapezoidal rule) with a zero-order hold on the torque.
    control_period_s: float = 0.0
    # The sensors between the plant and the controllers, by registered name (each its
    # spec's dataclass), chained in the registry's order; left out: exact measurement.
    sensors: dict[str, Any] = field(default_factory=dict)
    # A scenario whose comparison figures `compare` sets beside this one's ("" for none).
    reference_scenario: str = ""
    # Additive disturbance torque on the arm.
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    # Model mismatch: the controllers' inertia (M_hat, the adaptive parameter box) is the
    # simulated arm's scaled by this.
    controller_inertia_scale: float = 1.0
    # A payload on the simulated arm.
    payload: PayloadConfig = field(default_factory=PayloadConfig)
    # The actuators deliver this fraction of torque_limits_nm (the limits the controllers
    # were designed for); the Saturation block uses the product.
    actuator_limit_scale: float = 1.0
    # Integration settings.
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    # The arm's driver behind LCM (``robot``, ``drive``: ``assembly.driver``).
    driver: DriverConfig = field(default_factory=DriverConfig)

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)

    @property
    def num_joints(self) -> int:
        """The model's degrees of freedom (what every per-joint field must match)."""
        return self.model_facts().num_joints

    def model_facts(self):
        """The model's ``ModelFacts`` (joints, limits), read once per file version."""
        return model_facts(self.model, self.model_options)

    def load_arm(self, builder=None, *, controller: bool = False, gravity: bool = True,
                 scene_graph: bool = False):
        """The simulated arm (or, ``controller``, the controller's model) as a finalized
        ``MultibodyPlant`` (``assembly.arm.load_arm`` with the scenario's options), added to
        ``builder`` if given: without a scene graph unless asked (a plant connected to one
        has SceneGraph compute every geometry's pose at each derivative evaluation, which
        only a visualiser needs: 40 us per millisecond of a Panda's sampled loop)."""
        model = self.controller_model if controller and self.controller_model else self.model
        if builder is not None and not scene_graph:
            return builder.AddSystem(load_arm(model, None, self.model_options, gravity=gravity))
        return load_arm(model, builder, self.model_options, gravity=gravity)

    @property
    def actuator_limits_nm(self) -> np.ndarray:
        """What the actuators deliver: ``torque_limits_nm * actuator_limit_scale``."""
        return np.asarray(self.torque_limits_nm, dtype=float) * self.actuator_limit_scale

    def with_run_window(self, duration_s: float | None = None,
                        steady_state_from_s: float | None = None) -> "Scenario":
        """A copy with the given run length and steady-state start (None: keep), checked to
        leave a steady state inside the run (a study's figure of merit is taken there).

        Raises:
            ValueError: one line, if the steady state starts at or after the end.
        """
        s = copy.deepcopy(self)
        if duration_s:
            if not (math.isfinite(duration_s) and duration_s > 0):
                raise ValueError(f"the run's duration must be positive; got {duration_s}")
            s.duration_s = float(check_duration(duration_s, "the run's duration"))
        if steady_state_from_s is not None:
            s.steady_state_from_s = float(steady_state_from_s)
        if not s.steady_state_from_s >= 0:
            raise ValueError(f"the steady state must start at >= 0 s; got {s.steady_state_from_s:g}")
        if not s.steady_state_from_s < s.duration_s:
            raise ValueError(f"the steady state starts at {s.steady_state_from_s:g} s, not "
                             f"within the {s.duration_s:g} s runs (set the steady-state start)")
        return s


# ----- files ---------------------------------------------------------------------------


def shipped_scenarios() -> dict[str, str]:
    """Names and paths of the scenario files shipped in ``models/`` (``*.cases.yaml`` are
    robustness case lists, not scenarios)."""
    folder = models_dir()
    return {f[: -len(".yaml")]: os.path.join(folder, f) for f in sorted(os.listdir(folder))
            if f.endswith(".yaml") and not f.endswith(".cases.yaml")}


def scenario_path(name_or_file: str) -> str:
    """The YAML file of a shipped scenario name, or the given file."""
    shipped = shipped_scenarios()
    if name_or_file in shipped:
        return shipped[name_or_file]
    if isinstance(name_or_file, str) and os.path.isfile(name_or_file):
        return os.path.abspath(name_or_file)
    raise ValueError(f"unknown scenario {describe(name_or_file)}: not a shipped scenario "
                     f"({', '.join(shipped)}) nor a file")


def load_scenario(name_or_file: str = DEFAULT_SCENARIO) -> "Scenario":
    """Loads a scenario by shipped name or YAML file, resolved for its model
    (``validate_scenario``).

    Raises:
        ValueError: one line naming the unknown name, the bad YAML field or the bad value.
    """
    path = scenario_path(name_or_file)
    raw = read_yaml_file(path, "scenario")
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ValueError(f"scenario file {path!r} must be a mapping of scenario fields; got "
                         f"{type(raw).__name__}")
    scenario = _merged(Scenario(), raw)
    folder = os.path.dirname(path)
    for attr in ("model", "controller_model", "waypoints_file"):
        value = getattr(scenario, attr)
        if value and not os.path.isabs(value) and os.path.isfile(os.path.join(folder, value)):
            setattr(scenario, attr, os.path.join(folder, value))
    packages = scenario.model_options.packages
    for name, place in packages.items():
        if not os.path.isabs(place):
            packages[name] = os.path.normpath(os.path.join(folder, place))
    return validate_scenario(scenario)


def apply_overrides(scenario: Scenario, overrides: dict) -> "Scenario":
    """A copy of ``scenario`` with ``overrides`` (fields of a scenario file, nested as there)
    applied, resolved. In ``controllers`` and ``sensors`` a block merges into the one the
    scenario has, and ``null`` removes it.

    Raises:
        ValueError: one line naming the unknown or mistyped field or the bad value.
    """
    if not isinstance(overrides, dict):
        raise ValueError(f"scenario overrides must be a mapping of fields; got "
                         f"{describe(overrides)}")
    return validate_scenario(_merged(scenario, overrides))


def _merged(scenario: Scenario, raw: dict) -> "Scenario":
    """``scenario`` with the document ``raw`` (a scenario file's fields) read over it."""
    raw = dict(raw)
    _moved(raw)
    blocks = {name: raw.pop(name) for name in BLOCK_FIELDS if name in raw}
    result = load_typed(Scenario, raw, defaults=copy.deepcopy(scenario))
    for name, lookup in BLOCK_FIELDS.items():
        merged = dict(copy.deepcopy(getattr(scenario, name)))
        given = blocks.get(name, {})
        if given is None:
            given = {}
        if not isinstance(given, dict):
            raise ValueError(f"scenario field {name!r} must map names to blocks; got "
                             f"{describe(given)}")
        for key, block in given.items():
            if block is None:
                merged.pop(key, None)
                continue
            spec = lookup(key) if isinstance(key, str) else lookup(str(key))
            if spec.config_type is None:
                raise ValueError(f"scenario '{name}.{key}': the {name[:-1]} takes no block")
            base = merged.get(key) or spec.config_type()
            merged[key] = load_typed(spec.config_type, block, defaults=copy.deepcopy(base),
                                     where=f"{name}.{key}.")
        setattr(result, name, merged)
    return result


# Fields of the scenario format before the registries, and where they went.
_MOVED = {"sensor_fault": "sensors: {position_freeze: {start_s, duration_s}}"}


def _moved(raw: dict) -> None:
    """Names where a field of the earlier format went (a controller's block, the sensors)."""
    for key in raw:
        name = str(key).replace("_", "-")
        if key not in Scenario.__dataclass_fields__ and name in controller_names():
            raise ValueError(f"scenario field {key!r} is a controller's block: write it under "
                             f"'controllers:' by the controller's name, as "
                             f"'controllers: {{{name}: ...}}'")
        if key in _MOVED:
            raise ValueError(f"scenario field {key!r} is now {_MOVED[key]}")
    options = raw.get("model_options")
    base = options.get("base") if isinstance(options, dict) else None
    if isinstance(base, dict) and ({"xyz_m", "rpy_deg"} & set(base)):
        raise ValueError("scenario fields 'model_options.base.xyz_m' and 'rpy_deg' are now "
                         "'model_options.base.pose', Drake's schema Transform: {translation: "
                         "[x, y, z], rotation: !Rpy {deg: [roll, pitch, yaw]}}")
    sensors = raw.get("sensors")
    if isinstance(sensors, dict):
        flat = sorted(k for k in sensors if k not in sensor_names())
        if flat and any(k in _FLAT_SENSOR_FIELDS for k in flat):
            raise ValueError(f"scenario field 'sensors.{flat[0]}': the sensors are blocks by "
                             f"name now ({', '.join(sensor_names())}), e.g. 'sensors: "
                             "{encoder: {counts_per_rev: 614400}}'")


_FLAT_SENSOR_FIELDS = ("encoder_counts_per_rev", "backward_difference_velocity",
                       "velocity_filter_cutoff_hz", "velocity_filter_damping",
                       "position_noise_std_rad", "noise_seed")


def load_gains_file(path: str) -> dict:
    """Reads a gains file (as ``satrise-drake tune`` and ``design`` write it): a mapping of
    registered controller names to their blocks; returns it as scenario overrides
    (``{"controllers": ...}``).

    Raises:
        ValueError: one line naming the missing file, the bad YAML or the unknown controller.
    """
    raw = read_yaml_file(path, "gains")
    if not isinstance(raw, dict) or not raw:
        raise ValueError(f"gains file {path!r} must map controller names to their blocks "
                         f"({', '.join(controller_names())})")
    for name in raw:
        if name not in controller_names():
            hint = str(name).replace("_", "-")
            hint = f"; write {hint!r}" if hint in controller_names() else ""
            raise ValueError(f"gains file {path!r}: unknown controller {describe(name)} "
                             f"(known: {', '.join(controller_names())}){hint}")
    return {"controllers": raw}


# ----- resolution and checks -------------------------------------------------------------


def validate_scenario(scenario: Scenario) -> "Scenario":
    """``scenario`` resolved for its model: a copy with the per-joint fields that follow the
    joint count filled in (see the module docstring), every field checked.

    Raises:
        ValueError: one line naming the first bad field.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"a scenario must be a Scenario; got {type(scenario).__name__}")
    s = copy.deepcopy(scenario)
    facts = _delegated("model", s.model_facts)
    n = facts.num_joints
    if s.waypoints_file:
        times, positions = _delegated("waypoints_file", read_waypoints, s.waypoints_file)
        s.trajectory.waypoint_times_s, s.trajectory.waypoint_positions_deg = times, positions
    if s.trajectory_from_initial_position:
        if not s.initial_position_deg:
            raise ValueError("scenario 'trajectory_from_initial_position' needs "
                             "'initial_position_deg' (the pose the trajectory starts from)")
        s.trajectory.home_deg = [float(v) for v in s.initial_position_deg]
    s.trajectory = _delegated("trajectory", s.trajectory.for_joints, n)
    trajectory = DesiredTrajectory(s.trajectory)
    if not s.initial_position_deg:
        s.initial_position_deg = np.degrees(trajectory.state(0.0)[:n]).tolist()
    if not s.initial_velocity_deg_s:
        s.initial_velocity_deg_s = [0.0] * n
    _finite_vector("initial_position_deg", s.initial_position_deg, n, LIMITS.max_angle_deg)
    _finite_vector("initial_velocity_deg_s", s.initial_velocity_deg_s, n, LIMITS.max_rate_deg_s)
    _check_initial_position(s.initial_position_deg, facts)
    if not s.torque_limits_nm:
        s.torque_limits_nm = _effort_limits(facts, s.model)
    positive_limits("scenario 'torque_limits_nm'", s.torque_limits_nm, n)
    s.friction = _delegated("friction", s.friction.for_joints, n)
    _scalar("duration_s", s.duration_s, positive=True)
    check_duration(s.duration_s, "scenario 'duration_s'")
    _scalar("steady_state_from_s", s.steady_state_from_s)
    period = s.control_period_s
    _scalar("control_period_s", period)
    if 0 < period < LIMITS.min_period_s:
        raise ValueError(f"scenario 'control_period_s' must be 0 (continuous) or at least "
                         f"{LIMITS.min_period_s:g} s; got {period}")
    for name in ("controller_inertia_scale", "actuator_limit_scale"):
        _scalar(name, getattr(s, name), positive=True)
    check_driver(s.driver, period)
    _check_effort(s, facts)
    for name in ("mass_kg", "attach_time_s"):
        _scalar(f"payload.{name}", getattr(s.payload, name))
    if s.payload.mass_kg > 0 and s.payload.link not in facts.moving_bodies:
        raise ValueError(f"scenario 'payload.link' must be a link of the model that moves "
                         f"({', '.join(facts.moving_bodies)}); got {describe(s.payload.link)}")
    if not (math.isfinite(s.payload.distance_m)
            and abs(s.payload.distance_m) <= MAX_PAYLOAD_DISTANCE_M):
        raise ValueError(f"scenario 'payload.distance_m' must be within "
                         f"+-{MAX_PAYLOAD_DISTANCE_M:g} m (a point on the link); "
                         f"got {s.payload.distance_m}")
    d = s.disturbance
    _delegated("disturbance", disturbance_arrays, n, d.sine_amplitude_nm,
               d.sine_frequency_rad_s, d.step_amplitude_nm, d.step_start_s, d.step_duration_s,
               d.sine_phase_rad)
    for name, block in s.controllers.items():
        spec = _delegated("controllers", controller_spec, name)
        reason = spec.applies_to(s)
        if reason:
            raise ValueError(f"scenario 'controllers.{name}': {reason} (remove the block)")
        _check_block(f"controllers.{name}", block, spec.config_type)
        _delegated(f"controllers.{name}", block.validate, n)
    for name, block in s.sensors.items():
        spec = _delegated("sensors", sensor_spec, name)
        if spec.sampled_only and period == 0:
            raise ValueError(f"scenario 'sensors.{name}' needs a sampled loop: set "
                             "'control_period_s' > 0")
        _check_block(f"sensors.{name}", block, spec.config_type)
        _delegated(f"sensors.{name}", block.validate, n, period)
    _check_simulation(s.simulation, s.duration_s, s.steady_state_from_s)
    crossed = first_limit_crossed(trajectory, s.duration_s, facts.position_lower,
                                  facts.position_upper, facts.velocity_limit,
                                  names=facts.joint_names)
    if crossed:
        raise ValueError(f"scenario 'trajectory' leaves the model's joint limits: {crossed} "
                         "(move the trajectory: its home_deg, offsets, amplitudes or waypoints)")
    return s


def _check_effort(s: "Scenario", facts) -> None:
    """The actuators' limits (``torque_limits_nm`` times ``actuator_limit_scale``) within the
    model's effort limits: Drake's plant clamps its actuation input at them, so a limit above
    would be a limit the loop never has."""
    for name, limit, effort in zip(facts.joint_names, s.actuator_limits_nm, facts.effort_limit):
        if limit > effort * (1 + 1e-9):
            raise ValueError(
                f"scenario 'torque_limits_nm': {limit:g} N m for joint {name!r} is above its "
                f"actuator's effort limit in {os.path.basename(s.model)!r}, {effort:g} N m (the "
                "plant clamps at it); lower the limit or raise the model's <limit effort>")


def _effort_limits(facts, model: str) -> list[float]:
    """The model's actuator effort limits, one per joint; one line naming the first joint
    without one."""
    for name, limit in zip(facts.joint_names, facts.effort_limit):
        if not math.isfinite(limit):
            raise ValueError(f"scenario 'torque_limits_nm': the model {os.path.basename(model)!r} "
                             f"gives joint {name!r} no effort limit; set torque_limits_nm (one "
                             "per joint, N m)")
    return [float(limit) for limit in facts.effort_limit]


def _check_initial_position(position_deg, facts) -> None:
    q = np.radians(np.asarray(position_deg, dtype=float))
    for i, name in enumerate(facts.joint_names):
        lower, upper = facts.position_lower[i], facts.position_upper[i]
        if not lower <= q[i] <= upper:
            raise ValueError(f"scenario 'initial_position_deg': joint {name!r} starts at "
                             f"{np.degrees(q[i]):.4g} deg, outside its limits "
                             f"[{np.degrees(lower):.4g}, {np.degrees(upper):.4g}] deg")


def _check_simulation(sim: SimulationConfig, duration_s: float,
                      steady_state_from_s: float) -> None:
    """What Drake's Simulator would refuse only once it runs, and the bounds on effort."""
    drake = sim.simulator
    rate = drake.target_realtime_rate
    _scalar("simulation.simulator.target_realtime_rate", rate)
    if rate > 0 and duration_s / rate > LIMITS.paced_wall_s:
        raise ValueError(f"scenario 'simulation.simulator.target_realtime_rate' {rate:g} paces "
                         f"the {duration_s:g} s run to {duration_s / rate:,.0f} s of wall time, "
                         f"above the limit of {LIMITS.paced_wall_s:g} s (0: as fast as it goes)")
    steady = max(duration_s - steady_state_from_s, 0.0)
    if steady > 0 and steady / sim.log_period_s < LIMITS.steady_samples:
        raise ValueError(f"scenario 'simulation.log_period_s' {sim.log_period_s:g} s leaves "
                         f"{int(steady / sim.log_period_s)} log samples in the steady state "
                         f"({steady:g} s); it needs at least {LIMITS.steady_samples}")
    for name in ("accuracy", "max_step_size"):
        _scalar(f"simulation.simulator.{name}", getattr(drake, name), positive=True)
    for name in ("switch_resolution_s", "log_period_s"):
        _scalar(f"simulation.{name}", getattr(sim, name), positive=True)
    if sim.stiffness not in STIFFNESS_CHOICES:
        raise ValueError(f"scenario 'simulation.stiffness' must be one of "
                         f"{', '.join(STIFFNESS_CHOICES)}; got {describe(sim.stiffness)}")
    schemes = GetIntegrationSchemes()
    if drake.integration_scheme not in schemes:
        raise ValueError(f"scenario 'simulation.simulator.integration_scheme' must be one of "
                         f"{', '.join(schemes)}; got {describe(drake.integration_scheme)}")
    if sim.switch_resolution_s > drake.max_step_size:
        raise ValueError(f"scenario 'simulation.switch_resolution_s' ({sim.switch_resolution_s:g} "
                         f"s) must not exceed 'simulation.simulator.max_step_size' "
                         f"({drake.max_step_size:g} s)")
    for name, value in (("simulation.simulator.max_step_size", drake.max_step_size),
                        ("simulation.switch_resolution_s", sim.switch_resolution_s)):
        if value < LIMITS.min_step_s:
            raise ValueError(f"scenario '{name}' must be at least {LIMITS.min_step_s:g} s; "
                             f"got {value:g}")
    if sim.log_period_s < LIMITS.min_period_s:
        raise ValueError(f"scenario 'simulation.log_period_s' must be at least "
                         f"{LIMITS.min_period_s:g} s; got {sim.log_period_s:g}")
    if duration_s / sim.log_period_s > LIMITS.log_samples:
        raise ValueError(f"scenario 'simulation.log_period_s' {sim.log_period_s:g} s would log "
                         f"{duration_s / sim.log_period_s:,.0f} samples in {duration_s:g} s, "
                         f"above the limit of {LIMITS.log_samples:,}")


def _check_block(field_name: str, block, config_type) -> None:
    if config_type is None or not isinstance(block, config_type):
        expected = config_type.__name__ if config_type else "no block"
        raise ValueError(f"scenario '{field_name}' must be a {expected}; got "
                         f"{type(block).__name__}")


def _delegated(field_name: str, check, *args):
    """Runs a system's own check of a scenario block; its message gets the field's name.
    Returns what the check returns."""
    try:
        return check(*args)
    except ValueError as error:
        raise ValueError(f"scenario '{field_name}': {error}") from None


def _scalar(name: str, value: float, *, positive: bool = False) -> None:
    """Raises naming ``name`` unless ``value`` is finite and > 0 (positive) or >= 0."""
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        raise ValueError(f"scenario '{name}' must be {'positive' if positive else '>= 0'}; "
                         f"got {value}")


def _finite_vector(name, value, n, bound: float) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (n,) or not np.all(np.isfinite(array)):
        raise ValueError(f"scenario '{name}' must hold {n} finite numbers (one per joint of "
                         f"the model); got {describe(value)}")
    if np.any(np.abs(array) > bound):
        raise ValueError(f"scenario '{name}' must be within +-{bound:g}; got {describe(value)}")
    return array
