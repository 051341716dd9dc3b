"""Scenario files, model loading, the controller registry, and the wiring of the tracking
loop: everything that turns a scenario into a Drake diagram."""

from satrise_drake.assembly.arm import (
    TwoLinkParameters,
    load_arm,
    models_dir,
    two_link_parameters,
)
from satrise_drake.assembly.controllers import (
    ControllerSpec,
    controller_label,
    controller_names,
    controller_spec,
    gain_space,
    register_controller,
    registered_controllers,
    unregister_controller,
)
from satrise_drake.assembly.experiment import (
    CONTEXT_FIELDS,
    Experiment,
    build_experiment,
    make_disturbance,
    make_sensors,
)
from satrise_drake.assembly.loop import TrackingLoop, add_tracking_loop
from satrise_drake.assembly.planar_arm import PlanarTwoLinkArm, planar_arm_urdf
from satrise_drake.assembly.scenario import (
    DEFAULT_SCENARIO,
    SaturatedRiseConfig,
    Scenario,
    SimulationConfig,
    apply_overrides,
    load_scenario,
    shipped_scenarios,
    validate_scenario,
)

__all__ = [
    "CONTEXT_FIELDS",
    "DEFAULT_SCENARIO",
    "ControllerSpec",
    "Experiment",
    "PlanarTwoLinkArm",
    "SaturatedRiseConfig",
    "Scenario",
    "SimulationConfig",
    "TrackingLoop",
    "TwoLinkParameters",
    "add_tracking_loop",
    "apply_overrides",
    "build_experiment",
    "controller_label",
    "controller_names",
    "controller_spec",
    "gain_space",
    "load_arm",
    "load_scenario",
    "make_disturbance",
    "make_sensors",
    "models_dir",
    "planar_arm_urdf",
    "register_controller",
    "registered_controllers",
    "shipped_scenarios",
    "two_link_parameters",
    "unregister_controller",
    "validate_scenario",
]
