"""The public API: what a user composes imports from the package's top."""

import importlib

import pytest

import satrise_drake

NAMES = ["SaturatedRiseController", "SaturatedRiseGains", "StateProjection",
         "PidAntiWindupController", "PidGains", "AdaptiveBoundedTorqueController", "AdaptiveGains",
         "JointFriction", "FrictionParams", "InertiaShaping", "DesiredTrajectory",
         "TrajectoryParams", "add_tracking_loop", "load_arm", "load_scenario", "simulate",
         "compare", "configure_simulator", "ControllerSpec", "register_controller",
         "PlanarTwoLinkArm", "planar_arm_urdf"]


@pytest.mark.parametrize("name", NAMES)
def test_each_name_imports_from_the_top(name):
    module = importlib.import_module("satrise_drake")
    assert getattr(module, name) is not None
    assert name in satrise_drake.__all__


def test_all_is_what_the_package_defines():
    assert sorted(set(satrise_drake.__all__)) == sorted(satrise_drake.__all__)
    for name in satrise_drake.__all__:
        assert hasattr(satrise_drake, name), name
