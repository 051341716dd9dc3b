"""Scenario files, model loading, the registries of controllers and sensors, and the wiring
of the tracking loop: everything that turns a scenario into a Drake diagram.

Importing this package registers the shipped controllers and sensors
(``assembly.controllers``, ``assembly.sensors``)."""

from satrise_drake.assembly import controllers, sensors
from satrise_drake.assembly.arm import (
    TwoLinkParameters,
    load_arm,
    models_dir,
    two_link_parameters,
)
from satrise_drake.assembly.experiment import (
    CONTEXT_FIELDS,
    Experiment,
    build_experiment,
    controller_block,
    make_disturbance,
    make_sensors,
)
from satrise_drake.assembly.loop import TrackingLoop, add_tracking_loop
from satrise_drake.assembly.planar_arm import PlanarTwoLinkArm, planar_arm_urdf
from satrise_drake.assembly.registry import (
    DEFAULT_CONTROLLER,
    ControllerSpec,
    SensorSpec,
    controller_label,
    controller_names,
    controller_spec,
    gain_space,
    register_controller,
    register_sensor,
    registered_controllers,
    registered_sensors,
    sensor_names,
    sensor_spec,
    unregister_controller,
    unregister_sensor,
)
from satrise_drake.assembly.scenario import (
    DEFAULT_SCENARIO,
    Scenario,
    SimulationConfig,
    apply_overrides,
    load_scenario,
    shipped_scenarios,
    validate_scenario,
)

__all__ = [
    "CONTEXT_FIELDS",
    "DEFAULT_CONTROLLER",
    "DEFAULT_SCENARIO",
    "ControllerSpec",
    "Experiment",
    "PlanarTwoLinkArm",
    "Scenario",
    "SensorSpec",
    "SimulationConfig",
    "TrackingLoop",
    "TwoLinkParameters",
    "add_tracking_loop",
    "apply_overrides",
    "build_experiment",
    "controller_block",
    "controller_label",
    "controller_names",
    "controller_spec",
    "controllers",
    "gain_space",
    "load_arm",
    "load_scenario",
    "make_disturbance",
    "make_sensors",
    "models_dir",
    "planar_arm_urdf",
    "register_controller",
    "register_sensor",
    "registered_controllers",
    "registered_sensors",
    "sensor_names",
    "sensor_spec",
    "sensors",
    "shipped_scenarios",
    "two_link_parameters",
    "unregister_controller",
    "unregister_sensor",
    "validate_scenario",
]
