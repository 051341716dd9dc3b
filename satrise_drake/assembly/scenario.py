"""Scenarios: dataclasses loaded from YAML with ``pydrake.common.yaml.yaml_load_typed``."""


import copy
import dataclasses
import math
import os
import re
import typing
from dataclasses import dataclass, field

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump, yaml_load_typed
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from satrise_drake.assembly.arm import models_dir
from satrise_drake.assembly.limits import LIMITS, check_duration
from satrise_drake.systems.adaptive_bounded import AdaptiveGains
from satrise_drake.systems.disturbance import disturbance_arrays
from satrise_drake.systems.friction import FrictionParams
from satrise_drake.systems.gains import SaturatedRiseGains, StateProjection
from satrise_drake.systems.per_joint import positive_limits
from satrise_drake.systems.pid_antiwindup import PidGains
from satrise_drake.systems.saturated_rise import check_sign_mode, initial_filter_vector
from satrise_drake.systems.trajectory import TrajectoryParams

DEFAULT_SCENARIO = "paper-experiment"


@dataclass
class SaturatedRiseConfig:
    """The saturated RISE controller of a scenario (its registry spec names this block)."""

    # Per-joint gains, eqs. (6)-(8), (11), (12).
    gains: SaturatedRiseGains = field(default_factory=SaturatedRiseGains)
    # How e_f and v are kept finite (see StateProjection).
    projection: StateProjection = field(default_factory=StateProjection)
    # "witness" (sign held as a mode, flipped by witness functions) or "plain" (SIGN_MODES).
    sign_mode: str = "witness"
    # e_f(0) per joint [-]; empty means 0 (section VI).
    initial_e_f: list[float] = field(default_factory=list)
    # v(0) per joint [-]; empty means 0, so that u(0) = 0 (section VI).
    initial_v: list[float] = field(default_factory=list)

    def validate(self, num_joints: int) -> "SaturatedRiseConfig":
        """Checks the block with the controller's own checks; returns self."""
        self.gains.validate(num_joints)
        self.projection.validate()
        check_sign_mode(self.sign_mode)
        for name in ("initial_e_f", "initial_v"):
            initial_filter_vector(name, getattr(self, name), num_joints)
        return self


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

    def _simulator_fields(self) -> dict:
        return {f.name: getattr(self.simulator, f.name) for f in SimulatorConfig.__fields__}

    def __eq__(self, other) -> bool:
        # pydrake's SimulatorConfig compares by identity: compare its fields.
        return (isinstance(other, SimulationConfig)
                and self._simulator_fields() == other._simulator_fields()
                and (self.switch_resolution_s, self.log_period_s)
                == (other.switch_resolution_s, other.log_period_s))

    def __reduce__(self):
        # pydrake's SimulatorConfig does not pickle (a scenario crosses to Dask workers by
        # pickle): carry its fields instead.
        return (_simulation_config, (self._simulator_fields(), self.switch_resolution_s,
                                     self.log_period_s))


def _simulation_config(simulator: dict, switch_resolution_s: float,
                       log_period_s: float) -> SimulationConfig:
    return SimulationConfig(SimulatorConfig(**simulator), switch_resolution_s, log_period_s)


@dataclass
class SensorConfig:
    """The measurement chain of a sampled loop, as the authors' real-time program had it (docs/hardware.md); each part optional."""

    # Encoder counts per revolution (614,400 on the testbed); 0 = exact positions.
    encoder_counts_per_rev: float = 0.0
    # Estimate velocity by backward difference of the measured positions (else exact).
    backward_difference_velocity: bool = False
    # Cut-off of the second-order low-pass on that estimate [Hz]; 0 = no filter.
    velocity_filter_cutoff_hz: float = 0.0
    # Damping of that filter (0.7071: Butterworth).
    velocity_filter_damping: float = 0.7071067811865476
    # Standard deviation of Gaussian noise on the measured positions [rad]; 0 = none.
    position_noise_std_rad: float = 0.0
    # Seed of that noise.
    noise_seed: float = 0.0

    @property
    def any(self) -> bool:
        return bool(self.encoder_counts_per_rev or self.backward_difference_velocity
                    or self.position_noise_std_rad)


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
class SensorFaultConfig:
    """Measured positions frozen at their last value for an interval."""

    # Start of the fault [s].
    position_freeze_start_s: float = 0.0
    # Its length [s]; 0 = no fault.
    position_freeze_duration_s: float = 0.0


@dataclass
class Scenario:
    """One closed-loop experiment: arm, trajectory, friction, limits, controller, timing."""

    # Name reported in summaries.
    name: str = DEFAULT_SCENARIO
    # The simulated arm (URDF; relative paths are looked up next to the scenario file, then
    # in the shipped models folder).
    model: str = "two_link_arm.urdf"
    # The controller's model for M_hat(q) (footnote 9); empty means the simulated arm.
    controller_model: str = ""
    # Simulated time [s].
    duration_s: float = 30.0
    # Steady-state metrics are taken over t >= this [s].
    steady_state_from_s: float = 10.0
    # q(0) per joint [deg].
    initial_position_deg: list[float] = field(default_factory=lambda: [360.0, -180.0])
    # q'(0) per joint [deg/s].
    initial_velocity_deg_s: list[float] = field(default_factory=lambda: [0.0, 0.0])
    # Desired trajectory (section VI).
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)
    # Torque limits |tau_i| <= torque_limits_nm[i] [N m] (Drake Saturation).
    torque_limits_nm: list[float] = field(default_factory=lambda: [60.0, 15.0])
    # Joint friction of the simulated arm (the controller does not know it).
    friction: FrictionParams = field(default_factory=FrictionParams)
    # The saturated RISE controller.
    saturated_rise: SaturatedRiseConfig = field(default_factory=SaturatedRiseConfig)
    # The PID baseline with anti-windup (section VI).
    pid_antiwindup: PidGains = field(default_factory=PidGains)
    # The adaptive bounded-torque baseline (section VI, two-joint arms only).
    adaptive_bounded: AdaptiveGains = field(default_factory=AdaptiveGains)
    # Control period [s]: 0 = continuous controllers; else every controller runs sampled
    # (trapezoidal rule) with a zero-order hold on the torque.
    control_period_s: float = 0.0
    # Sensors between the plant and the controllers (need control_period_s > 0).
    sensors: SensorConfig = field(default_factory=SensorConfig)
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
    # A sensor fault.
    sensor_fault: SensorFaultConfig = field(default_factory=SensorFaultConfig)
    # Integration settings.
    simulation: SimulationConfig = field(default_factory=SimulationConfig)

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)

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
    if os.path.isfile(name_or_file):
        return os.path.abspath(name_or_file)
    raise ValueError(f"unknown scenario {name_or_file!r}: not a shipped scenario "
                     f"({', '.join(shipped)}) nor a file")


def excerpt(value, limit: int = 60) -> str:
    """A short ``repr`` of ``value`` for a message (never a whole file)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 5]}...{text[-2:]}"


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key written twice in one mapping, and reads the
    numbers YAML 1.2 (and Drake's own reader) calls floats but YAML 1.1 does not: an exponent
    without a decimal point or without a sign (``1e-3``, ``2E5``, ``1.0e200``)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} appears twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_StrictLoader.yaml_implicit_resolvers = {
    first: list(resolvers) for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def read_yaml_file(path: str, kind: str):
    """The parsed contents of the YAML file ``path`` (a ``kind`` file, for the messages),
    read strictly: at most ``LIMITS.file_bytes``, no key twice in a mapping, no key of the
    top level that begins with ``_`` (Drake's reader would drop it silently).

    Raises:
        ValueError: one line: the file is missing, too large, or not valid YAML and why.
    """
    if not os.path.isfile(path):
        raise ValueError(f"{kind} file not found: {path!r}")
    size = os.path.getsize(path)
    if size > LIMITS.file_bytes:
        raise ValueError(f"{kind} file {path!r} has {size:,} bytes, above the limit of "
                         f"{LIMITS.file_bytes:,}")
    try:
        with open(path, encoding="utf-8") as f:
            raw = yaml.load(f, Loader=_StrictLoader)
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        message = " ".join(str(error).split())
        raise ValueError(f"{kind} file {path!r} is not valid YAML: {message[:200]}") from None
    if isinstance(raw, dict):
        hidden = sorted(str(key) for key in raw if str(key).startswith("_"))
        if hidden:
            raise ValueError(f"{kind} file {path!r}: unknown field {hidden[0]!r}")
    return raw


def load_scenario(name_or_file: str = DEFAULT_SCENARIO) -> Scenario:
    """Loads a scenario by shipped name or YAML file and validates it.

    Raises:
        ValueError: one line naming the unknown name, the bad YAML field or the bad value.
    """
    path = scenario_path(name_or_file)
    raw = read_yaml_file(path, "scenario")
    if raw is None:
        raw = {}
    _check_fields(Scenario, raw, prefix="")
    try:
        scenario = yaml_load_typed(schema=Scenario, data=yaml_dump(raw), defaults=Scenario())
    except Exception as error:  # noqa: BLE001 (any schema failure becomes one line)
        message = " ".join(str(error).split())
        raise ValueError(f"invalid scenario file {path!r}: {message}") from None
    folder = os.path.dirname(path)
    for attr in ("model", "controller_model"):
        value = getattr(scenario, attr)
        if value and not os.path.isabs(value) and os.path.isfile(os.path.join(folder, value)):
            setattr(scenario, attr, os.path.join(folder, value))
    return validate_scenario(scenario)


def apply_overrides(scenario: Scenario, overrides: dict) -> Scenario:
    """A copy of ``scenario`` with ``overrides`` (fields of a scenario file, nested as there)
    applied, validated.

    Raises:
        ValueError: one line naming the unknown or mistyped field or the bad value.
    """
    _check_fields(Scenario, overrides, prefix="")
    try:
        result = yaml_load_typed(schema=Scenario, data=yaml_dump(overrides),
                                 defaults=copy.deepcopy(scenario))
    except Exception as error:  # noqa: BLE001 (any schema failure becomes one line)
        raise ValueError(f"invalid scenario fields: {' '.join(str(error).split())}") from None
    return validate_scenario(result)


def gain_fields() -> list[str]:
    """The scenario fields that hold a registered controller's block (what a gains file may
    set)."""
    from satrise_drake.assembly.controllers import registered_controllers

    return [spec.scenario_field for spec in registered_controllers() if spec.scenario_field]


def load_gains_file(path: str) -> dict:
    """Reads a gains file (as ``satrise-drake tune`` writes): a mapping of some of the
    controllers' scenario blocks (``gain_fields``) to their values.

    Raises:
        ValueError: one line naming the missing file, the bad YAML or the unknown field.
    """
    raw = read_yaml_file(path, "gains")
    known = gain_fields()
    if not isinstance(raw, dict) or not raw:
        raise ValueError(f"gains file {path!r} must map controller gain blocks "
                         f"({', '.join(known)})")
    unknown = set(raw) - set(known)
    if unknown:
        raise ValueError(f"gains file {path!r}: unknown field {min(unknown)!r} "
                         f"(known: {', '.join(known)})")
    return raw


def validate_scenario(scenario: Scenario) -> Scenario:
    """Checks sizes, signs and finiteness of every field; returns the scenario.

    Raises:
        ValueError: naming the first bad field.
    """
    n = len(scenario.initial_position_deg)
    if n == 0:
        raise ValueError("scenario 'initial_position_deg' must have one entry per joint")
    _finite_vector("initial_position_deg", scenario.initial_position_deg, n)
    _finite_vector("initial_velocity_deg_s", scenario.initial_velocity_deg_s, n)
    positive_limits("scenario 'torque_limits_nm'", scenario.torque_limits_nm, n)
    for name in ("duration_s",):
        value = getattr(scenario, name)
        if not math.isfinite(value) or value <= 0:
            raise ValueError(f"scenario '{name}' must be positive; got {value}")
    check_duration(scenario.duration_s, "scenario 'duration_s'")
    if not math.isfinite(scenario.steady_state_from_s) or scenario.steady_state_from_s < 0:
        raise ValueError("scenario 'steady_state_from_s' must be >= 0; "
                         f"got {scenario.steady_state_from_s}")
    period = scenario.control_period_s
    if not math.isfinite(period) or period < 0:
        raise ValueError(f"scenario 'control_period_s' must be >= 0 (0 = continuous); "
                         f"got {period}")
    if 0 < period < LIMITS.min_period_s:
        raise ValueError(f"scenario 'control_period_s' must be 0 (continuous) or at least "
                         f"{LIMITS.min_period_s:g} s; got {period}")
    for name in ("controller_inertia_scale", "actuator_limit_scale"):
        _scalar(name, getattr(scenario, name), positive=True)
    for name in ("mass_kg", "attach_time_s"):
        _scalar(f"payload.{name}", getattr(scenario.payload, name))
    if not (math.isfinite(scenario.payload.distance_m)
            and abs(scenario.payload.distance_m) <= MAX_PAYLOAD_DISTANCE_M):
        raise ValueError(f"scenario 'payload.distance_m' must be within "
                         f"+-{MAX_PAYLOAD_DISTANCE_M:g} m (a point on the link); "
                         f"got {scenario.payload.distance_m}")
    for name in ("position_freeze_start_s", "position_freeze_duration_s"):
        _scalar(f"sensor_fault.{name}", getattr(scenario.sensor_fault, name))
    d = scenario.disturbance
    _delegated("disturbance", disturbance_arrays, n, d.sine_amplitude_nm,
               d.sine_frequency_rad_s, d.step_amplitude_nm, d.step_start_s, d.step_duration_s,
               d.sine_phase_rad)
    sensors = scenario.sensors
    if sensors.any and scenario.control_period_s == 0:
        raise ValueError("scenario 'sensors' need a sampled loop: set 'control_period_s' > 0")
    for name in ("encoder_counts_per_rev", "velocity_filter_cutoff_hz", "position_noise_std_rad",
                 "noise_seed"):
        _scalar(f"sensors.{name}", getattr(sensors, name))
    for name in ("encoder_counts_per_rev", "noise_seed"):
        value = getattr(sensors, name)
        if value != int(value):
            raise ValueError(f"scenario 'sensors.{name}' must be a whole number; got {value}")
    if sensors.velocity_filter_cutoff_hz and not sensors.backward_difference_velocity:
        raise ValueError("scenario 'sensors.velocity_filter_cutoff_hz' filters the backward "
                         "difference: set 'sensors.backward_difference_velocity: true'")
    _check_simulation(scenario.simulation, scenario.duration_s)
    scenario.trajectory.arrays(n)
    scenario.friction.arrays(n)
    from satrise_drake.assembly.controllers import registered_controllers

    for spec in registered_controllers():
        if spec.scenario_field is None:
            continue
        if spec.scenario_field == "adaptive_bounded" and n != 2:
            continue  # the planar two-link law; its spec refuses other arms when built
        _delegated(spec.scenario_field, getattr(scenario, spec.scenario_field).validate, n)
    return scenario


# A payload is a point on its link: farther than this from the link's frame it is not.
MAX_PAYLOAD_DISTANCE_M = 10.0


def _check_simulation(sim: SimulationConfig, duration_s: float) -> None:
    """What Drake's Simulator would refuse only once it runs, and the bounds on effort."""
    drake = sim.simulator
    for name in ("accuracy", "max_step_size"):
        _scalar(f"simulation.simulator.{name}", getattr(drake, name), positive=True)
    for name in ("switch_resolution_s", "log_period_s"):
        _scalar(f"simulation.{name}", getattr(sim, name), positive=True)
    schemes = GetIntegrationSchemes()
    if drake.integration_scheme not in schemes:
        raise ValueError(f"scenario 'simulation.simulator.integration_scheme' must be one of "
                         f"{', '.join(schemes)}; got {excerpt(drake.integration_scheme)}")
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


def _delegated(field_name: str, check, *args) -> None:
    """Runs a system's own check of a scenario block; its message gets the field's name."""
    try:
        check(*args)
    except ValueError as error:
        raise ValueError(f"scenario '{field_name}': {error}") from None


def _check_fields(schema, raw, prefix: str) -> None:
    """Names the first unknown or mistyped field of ``raw`` against dataclass ``schema``."""
    if not isinstance(raw, dict):
        where = prefix.rstrip(".")
        what = f"scenario field '{where}'" if where else "a scenario file"
        raise ValueError(f"{what} must be a mapping of fields; got {type(raw).__name__} "
                         f"{excerpt(raw)}")
    hints = typing.get_type_hints(schema)
    for key, value in raw.items():
        name = f"{prefix}{key}"
        if key not in hints:
            known = ", ".join(f.name for f in dataclasses.fields(schema))
            raise ValueError(f"unknown scenario field '{name}' (known: {known})")
        kind = hints[key]
        if dataclasses.is_dataclass(kind):
            _check_fields(kind, value, prefix=f"{name}.")
        elif kind is float and not _is_number(value):
            raise ValueError(f"scenario field '{name}' must be a number; got {excerpt(value)}")
        elif kind is bool and not isinstance(value, bool):
            raise ValueError(f"scenario field '{name}' must be true or false; got {excerpt(value)}")
        elif kind is str and not isinstance(value, str):
            raise ValueError(f"scenario field '{name}' must be a string; got {excerpt(value)}")
        elif typing.get_origin(kind) is list and (
                not isinstance(value, list) or not all(_is_number(v) for v in value)):
            raise ValueError(f"scenario field '{name}' must be a list of numbers; got {excerpt(value)}")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _scalar(name: str, value: float, *, positive: bool = False) -> None:
    """Raises naming ``name`` unless ``value`` is finite and > 0 (positive) or >= 0."""
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        raise ValueError(f"scenario '{name}' must be {'positive' if positive else '>= 0'}; "
                         f"got {value}")


def _finite_vector(name, value, n) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (n,) or not np.all(np.isfinite(array)):
        raise ValueError(f"scenario '{name}' must hold {n} finite numbers; got {value}")
    return array
