"""satrise-drake: the saturated RISE controller (Fischer et al., IEEE TAC 2014) in Drake.

What a user composes, in one place::

    from satrise_drake import (SaturatedRiseController, SaturatedRiseGains, DesiredTrajectory,
                               JointFriction, FrictionParams, add_tracking_loop, load_arm,
                               configure_simulator)

and the runs of a scenario (``load_scenario``, ``simulate``, ``compare``); the URDF of a planar
two-link arm of your own, from its ``(p1, p2, p3)`` or its links (``PlanarTwoLinkArm``,
``planar_arm_urdf``). The layers beneath (``systems``, ``assembly``, ``runs``, ``outputs``,
``studies``) hold the rest.

The names are imported when first used (``import satrise_drake`` itself loads no Drake), so
the command line starts, and hears its signals, before the heavy imports.
"""

import importlib

__version__ = "0.1.0"

# Each public name and the module that defines it.
_PUBLIC = {
    "satrise_drake.assembly": (
        "CONTEXT_FIELDS", "ControllerSpec", "PlanarTwoLinkArm", "Scenario", "SensorSpec",
        "TrackingLoop", "add_tracking_loop", "build_experiment", "controller_names",
        "load_arm", "load_scenario", "planar_arm_urdf", "register_controller",
        "register_sensor", "unregister_controller", "unregister_sensor"),
    "satrise_drake.runs": ("Comparison", "Run", "Summary", "compare", "configure_simulator",
                           "simulate"),
    "satrise_drake.systems": (
        "AdaptiveBoundedTorqueController", "AdaptiveGains", "DesiredTrajectory",
        "FrictionParams", "InertiaShaping", "JointFriction", "PidAntiWindupController",
        "PidGains", "SaturatedRiseController", "SaturatedRiseGains", "StateProjection",
        "TrajectoryParams"),
}
_MODULE_OF = {name: module for module, names in _PUBLIC.items() for name in names}
# (`__all__` below lists the same names, literally, for the tools that read it.)

__all__ = [
    "CONTEXT_FIELDS",
    "AdaptiveBoundedTorqueController",
    "AdaptiveGains",
    "Comparison",
    "ControllerSpec",
    "DesiredTrajectory",
    "FrictionParams",
    "InertiaShaping",
    "JointFriction",
    "PidAntiWindupController",
    "PidGains",
    "PlanarTwoLinkArm",
    "Run",
    "SaturatedRiseController",
    "SaturatedRiseGains",
    "Scenario",
    "SensorSpec",
    "StateProjection",
    "Summary",
    "TrackingLoop",
    "TrajectoryParams",
    "__version__",
    "add_tracking_loop",
    "build_experiment",
    "compare",
    "configure_simulator",
    "controller_names",
    "load_arm",
    "load_scenario",
    "planar_arm_urdf",
    "register_controller",
    "register_sensor",
    "simulate",
    "unregister_controller",
    "unregister_sensor",
]


def __getattr__(name: str):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'satrise_drake' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
