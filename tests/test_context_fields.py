"""CONTEXT_FIELDS is what a built diagram takes from its Context: a run on a reused diagram
that differs in any one of them equals a run on a diagram built for it."""

import copy
import dataclasses
import os

import numpy as np
import pytest

from satrise_drake.assembly import CONTEXT_FIELDS, Scenario, load_scenario
from satrise_drake.assembly.sensors.position_freeze import PositionFreezeConfig
from satrise_drake.runs.simulate import Runner, simulate

CHANGES = {
    "name": lambda s: setattr(s, "name", "renamed"),
    "duration_s": lambda s: setattr(s, "duration_s", 0.3),
    "steady_state_from_s": lambda s: setattr(s, "steady_state_from_s", 0.05),
    "reference_scenario": lambda s: setattr(s, "reference_scenario", "paper-experiment"),
    "initial_position_deg": lambda s: setattr(s, "initial_position_deg", [30.0, -40.0]),
    "initial_velocity_deg_s": lambda s: setattr(s, "initial_velocity_deg_s", [10.0, -5.0]),
    "friction": lambda s: setattr(s, "friction", s.friction.scaled([1.3, 0.7])),
    "payload": lambda s: (setattr(s.payload, "mass_kg", 0.4),
                          setattr(s.payload, "attach_time_s", 0.1)),
}


def test_exactly_the_context_fields_leave_the_diagram_as_it_is():
    """Over every field of a scenario, changed in a way its type allows: a Runner's diagram
    takes the change if and only if the field is one of CONTEXT_FIELDS (and this file's
    CHANGES names them all)."""
    assert set(CONTEXT_FIELDS) == set(CHANGES)
    base = load_scenario()
    runner = Runner(base, "pid-antiwindup")
    accepted = set()
    for field in dataclasses.fields(Scenario):
        changed = copy.deepcopy(base)
        if field.name in CHANGES:
            CHANGES[field.name](changed)
        else:
            OTHER_CHANGES[field.name](changed)
        if runner.accepts(changed):
            accepted.add(field.name)
    assert accepted == set(CONTEXT_FIELDS)


# A change of every other field (each needs a new diagram).
OTHER_CHANGES = {
    "model": lambda s: setattr(s, "model", "docs/results/own-arm/published_arm.urdf"),
    "controller_model": lambda s: setattr(s, "controller_model",
                                          "docs/results/own-arm/published_arm.urdf"),
    "trajectory": lambda s: setattr(s.trajectory, "amplitude_deg", [50.0, 50.0]),
    "torque_limits_nm": lambda s: setattr(s, "torque_limits_nm", [50.0, 12.0]),
    "controllers": lambda s: setattr(s.controllers["pid-antiwindup"], "kp", [100.0, 10.0]),
    "control_period_s": lambda s: setattr(s, "control_period_s", 1e-3),
    "sensors": lambda s: s.sensors.update(
        position_freeze=PositionFreezeConfig(start_s=0.1, duration_s=0.05)),
    "disturbance": lambda s: (setattr(s.disturbance, "step_amplitude_nm", [1.0, 0.1])),
    "controller_inertia_scale": lambda s: setattr(s, "controller_inertia_scale", 1.1),
    "actuator_limit_scale": lambda s: setattr(s, "actuator_limit_scale", 0.9),
    "simulation": lambda s: setattr(s.simulation, "log_period_s", 2e-3),
    "model_options": lambda s: setattr(s.model_options.base.pose, "translation", [0.0, 0.0, 0.5]),
    "trajectory_from_initial_position": lambda s: setattr(
        s, "trajectory_from_initial_position", True),
    "waypoints_file": lambda s: setattr(s, "waypoints_file", os.path.join(
        os.path.dirname(__file__), "data", "waypoints.csv")),
    "gravity_feedforward": lambda s: setattr(s, "gravity_feedforward", True),
    "damping_feedforward": lambda s: setattr(s, "damping_feedforward", True),
    "driver": lambda s: setattr(s.driver, "gravity_compensation", False),
}


@pytest.mark.parametrize("field", CONTEXT_FIELDS)
def test_a_reused_diagram_gives_the_run_of_a_new_one(field):
    base = load_scenario()
    base.duration_s, base.steady_state_from_s = 0.2, 0.1
    changed = copy.deepcopy(base)
    CHANGES[field](changed)
    runner = Runner(base, "pid-antiwindup")
    assert runner.accepts(changed)
    reused, fresh = runner.run(changed), simulate(changed, "pid-antiwindup")
    assert reused.summary.scenario == fresh.summary.scenario == changed.name
    np.testing.assert_array_equal(reused.t, fresh.t)
    for name, array in fresh.arrays.items():
        np.testing.assert_array_equal(reused[name], array, err_msg=f"{field}: {name}")
    assert reused.summary.rms_error_deg == fresh.summary.rms_error_deg


def test_any_other_field_needs_a_new_diagram():
    base = load_scenario()
    changed = copy.deepcopy(base)
    changed.torque_limits_nm = [50.0, 12.0]
    assert not Runner(base, "pid-antiwindup").accepts(changed)


def test_a_payload_from_the_start_too():
    base = load_scenario()
    base.duration_s, base.steady_state_from_s = 0.2, 0.1
    changed = copy.deepcopy(base)
    changed.payload.mass_kg = 0.4  # attach_time_s 0: set with the Context
    reused = Runner(base, "pid-antiwindup").run(changed)
    fresh = simulate(changed, "pid-antiwindup")
    np.testing.assert_array_equal(reused["q"], fresh["q"])
    assert not np.array_equal(fresh["q"], simulate(base, "pid-antiwindup")["q"])
