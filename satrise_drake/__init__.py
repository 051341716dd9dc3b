"""satrise-drake: the saturated RISE controller (Fischer et al., IEEE TAC 2014) in Drake.

What a user composes, in one place::

    from satrise_drake import (SaturatedRiseController, SaturatedRiseGains, DesiredTrajectory,
                               JointFriction, FrictionParams, add_tracking_loop, load_arm,
                               configure_simulator)

and the runs of a scenario (``load_scenario``, ``simulate``, ``compare``); the URDF of a planar
two-link arm of your own, from its ``(p1, p2, p3)`` or its links (``PlanarTwoLinkArm``,
``planar_arm_urdf``). The layers beneath (``systems``, ``assembly``, ``runs``, ``outputs``,
``studies``) hold the rest.
"""

from satrise_drake.assembly import (
    CONTEXT_FIELDS,
    ControllerSpec,
    PlanarTwoLinkArm,
    Scenario,
    TrackingLoop,
    add_tracking_loop,
    build_experiment,
    controller_names,
    load_arm,
    load_scenario,
    planar_arm_urdf,
    register_controller,
    unregister_controller,
)
from satrise_drake.runs import Run, Summary, compare, configure_simulator, simulate
from satrise_drake.systems import (
    AdaptiveBoundedTorqueController,
    AdaptiveGains,
    DesiredTrajectory,
    FrictionParams,
    InertiaShaping,
    JointFriction,
    PidAntiWindupController,
    PidGains,
    SaturatedRiseController,
    SaturatedRiseGains,
    StateProjection,
    TrajectoryParams,
)

__version__ = "0.1.0"

__all__ = [
    "CONTEXT_FIELDS",
    "AdaptiveBoundedTorqueController",
    "AdaptiveGains",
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
    "simulate",
    "unregister_controller",
]
