"""Disturbance, model mismatch, payload, weaker actuators, sensor fault, robustness matrix."""

import json

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractValue
from pydrake.systems.analysis import Simulator

from satrise_drake.assembly import load_arm, load_scenario
from satrise_drake.assembly.experiment import (
    attach_payload,
    build_experiment,
    make_controller,
    make_disturbance,
)
from satrise_drake.assembly.scenario import validate_scenario
from satrise_drake.cli import main
from satrise_drake.runs import simulate
from satrise_drake.runs.robustness import load_cases
from satrise_drake.runs.simulate import make_simulator
from satrise_drake.studies.parameters import apply_value
from satrise_drake.systems import InertiaShaping
from satrise_drake.systems.disturbance import DisturbanceTorque
from satrise_drake.systems.sensors import PositionFreeze


def test_disturbance_is_sines_plus_a_pulse():
    d = DisturbanceTorque([3.0, 0.5], [5.0, 7.0], [2.0, -1.0], step_start_s=1.0, step_duration_s=0.5)
    context = d.CreateDefaultContext()
    for t, on in ((0.3, 0.0), (1.0, 1.0), (1.49, 1.0), (1.5, 0.0)):
        context.SetTime(t)
        expected = np.array([3.0 * np.sin(5 * t), 0.5 * np.sin(7 * t)]) + on * np.array([2.0, -1.0])
        np.testing.assert_allclose(d.GetOutputPort("generalized_force").Eval(context), expected)


def test_disturbance_sines_have_a_phase_each():
    a, w, phi, b = [3.0, 0.5], [5.0, 7.0], [0.4, np.pi / 2], [2.0, -1.0]
    d = DisturbanceTorque(a, w, b, step_start_s=1.0, step_duration_s=0.5, sine_phase_rad=phi)
    converted = d.ToAutoDiffXd()  # the phase survives the scalar conversion
    context, autodiff_context = d.CreateDefaultContext(), converted.CreateDefaultContext()
    for t, on in ((0.0, 0.0), (0.3, 0.0), (1.0, 1.0), (1.49, 1.0), (1.5, 0.0), (2.7, 0.0)):
        context.SetTime(t)
        autodiff_context.SetTime(t)
        # by hand: joint 1 a shifted sine, joint 2 a cosine, plus the pulse
        expected = [3.0 * np.sin(5 * t + 0.4) + 2.0 * on, 0.5 * np.cos(7 * t) - 1.0 * on]
        np.testing.assert_allclose(d.GetOutputPort("generalized_force").Eval(context), expected,
                                   rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(d.torque(t), expected, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(
            ExtractValue(converted.GetOutputPort("generalized_force").Eval(autodiff_context))
            .ravel(), expected, rtol=1e-14, atol=1e-14)
    with pytest.raises(ValueError, match="'sine_phase_rad' must hold 2 finite numbers"):
        DisturbanceTorque(a, w, sine_phase_rad=[0.1])
    with pytest.raises(ValueError, match="'sine_phase_rad' must hold 2 finite numbers"):
        DisturbanceTorque(a, w, sine_phase_rad=[0.1, np.inf])
    with pytest.raises(ValueError, match="'sine_phase_rad' is the phase of a sine"):
        DisturbanceTorque(step_amplitude_nm=b, sine_phase_rad=[0.1, 0.2])


def test_disturbance_phase_is_a_scenario_field_a_sweep_can_vary():
    scenario = load_scenario()
    scenario.disturbance.sine_amplitude_nm = [3.0, 0.3]
    scenario.disturbance.sine_frequency_rad_s = [5.0, 7.0]
    scenario.disturbance.sine_phase_rad = [0.0, 0.0]
    apply_value(scenario, "disturbance.sine_phase_rad[1]", np.pi / 2)
    d = make_disturbance(validate_scenario(scenario))
    context = d.CreateDefaultContext()
    context.SetTime(0.25)
    np.testing.assert_allclose(d.GetOutputPort("generalized_force").Eval(context),
                               [3.0 * np.sin(1.25), 0.3 * np.cos(1.75)], rtol=1e-14)
    scenario.disturbance.sine_phase_rad = [0.1, 0.2, 0.3]
    with pytest.raises(ValueError, match="scenario 'disturbance': disturbance 'sine_phase_rad' "
                                         "must hold 2 finite numbers"):
        validate_scenario(scenario)


def test_disturbance_reaches_the_plant():
    scenario = load_scenario()
    scenario.disturbance.step_amplitude_nm = [0.0, 2.0]
    scenario.friction = scenario.friction.scaled([0.0, 0.0])
    scenario.initial_position_deg = [0.0, 0.0]
    scenario.trajectory.ramp_per_s3 = [0.0, 0.0]   # q_d = 0: the arm is pushed only by d
    scenario.controllers["pid-antiwindup"].kp = [0.0, 0.0]
    scenario.controllers["pid-antiwindup"].ki = [0.0, 0.0]
    scenario.controllers["pid-antiwindup"].kd = [0.0, 0.0]
    run = simulate(scenario, "pid-antiwindup", duration_s=0.2)
    # M q'' = (0, 2): q'' = M^-1 (0, 2), from rest, with q2 = 0 for the mass matrix
    m = np.array([[1.07, 0.10], [0.10, 0.09]])
    expected = 0.5 * np.linalg.solve(m, [0.0, 2.0]) * 0.2 ** 2
    np.testing.assert_allclose(run["q"][-1], expected, rtol=0.05)


@pytest.mark.slow
def test_inertia_mismatch_scales_m_hat_and_the_adaptive_box():
    plant = load_arm("two_link_arm.urdf")
    shaping = InertiaShaping(plant, inertia_scale=1.2)
    np.testing.assert_allclose(shaping.mass_matrix([0.0, 0.3]),
                               1.2 * InertiaShaping(plant).mass_matrix([0.0, 0.3]))
    scenario = load_scenario()
    nominal = make_controller(scenario, "adaptive-bounded")
    scenario.controller_inertia_scale = 0.9
    mismatched = make_controller(scenario, "adaptive-bounded")
    context = mismatched.CreateDefaultContext()
    np.testing.assert_allclose(mismatched.estimates(context)[:3],
                               0.9 * nominal.estimates(nominal.CreateDefaultContext())[:3])
    assert np.all(mismatched.torque_bound < nominal.torque_bound)


def test_payload_adds_a_point_mass_to_link_2():
    scenario = load_scenario()
    scenario.payload.mass_kg, scenario.payload.distance_m = 0.5, 0.35
    experiment = build_experiment(scenario)
    simulator = make_simulator(experiment)
    plant = experiment.loop.plant
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, [0.0, 0.0])
    before = plant.CalcMassMatrix(plant_context)
    attach_payload(experiment.loop.plant, simulator.get_mutable_context(), scenario)
    after = plant.CalcMassMatrix(plant_context)
    # a point mass m at distance d on link 2, with l1 = 0.4 and q2 = 0:
    m, d, l1 = 0.5, 0.35, 0.4
    np.testing.assert_allclose(after - before, m * np.array([[(l1 + d) ** 2, d * (l1 + d)],
                                                             [d * (l1 + d), d ** 2]]), atol=1e-12)
    scenario.payload.link = "link9"
    with pytest.raises(ValueError, match=r"'payload.link' must be a link of the model that moves "
                                         r"\(link1, link2\); got 'link9'"):
        build_experiment(scenario)


def test_weak_actuators_clip_at_the_lower_limits():
    scenario = load_scenario()
    scenario.actuator_limit_scale = 0.5
    run = simulate(scenario, "pid-antiwindup", duration_s=0.2)
    np.testing.assert_allclose(np.max(np.abs(run["tau"]), axis=0), [30.0, 7.5])
    assert np.max(np.abs(run["u"][:, 0])) == pytest.approx(60.0)  # it asked for its design limit


def test_position_freeze_holds_the_last_good_reading():
    freeze = PositionFreeze(2, start_s=0.01, duration_s=0.005, period=1e-3)
    context = freeze.CreateDefaultContext()
    freeze.get_input_port().FixValue(context, [0.0, 0.0, 1.0, 1.0])
    simulator = Simulator(freeze, context)
    simulator.Initialize()
    context = simulator.get_mutable_context()
    for k in range(1, 20):
        t = k * 1e-3
        simulator.AdvanceTo(t - 5e-4)
        freeze.get_input_port().FixValue(context, [t, -t, 1.0, 1.0])
        simulator.AdvanceTo(t)
        out = freeze.get_output_port().Eval(context)
        if 0.01 <= t < 0.015:
            np.testing.assert_allclose(out, [0.009, -0.009, 1.0, 1.0])
        else:
            np.testing.assert_allclose(out, [t, -t, 1.0, 1.0])


def test_robustness_case_files(tmp_path):
    cases = load_cases()
    assert [c.name for c in cases][:3] == ["nominal", "disturbance", "inertia-mismatch"]
    assert cases[2].scenario.controller_inertia_scale == 1.2
    assert cases[0].scenario.duration_s == 20.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("cases:\n  - name: a\n    overrides: {payloud: {mass_kg: 1}}\n")
    with pytest.raises(ValueError, match="robustness case 'a': unknown scenario field 'payloud'"):
        load_cases(str(bad))
    bad.write_text("cases:\n  - name: a\n  - name: a\n")
    with pytest.raises(ValueError, match="appears twice"):
        load_cases(str(bad))


def test_robustness_command_writes_its_report(tmp_path, capsys):
    cases = tmp_path / "cases.yaml"
    cases.write_text(
        "duration_s: 0.3\nsteady_state_from_s: 0.15\ncases:\n  - name: nominal\n"
        "  - name: fault\n    overrides:\n"
        "      sensors: {position_freeze: {start_s: 0.1, duration_s: 0.05}}\n")
    out = tmp_path / "rob"
    assert main(["robustness", "--cases", str(cases), "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "robustness.json").read_text())
    assert list(data["cases"]) == ["nominal", "fault"]
    for case in data["cases"].values():
        assert set(case["controllers"]) == {"pid-antiwindup", "adaptive-bounded", "saturated-rise"}
        for summary in case["controllers"].values():
            assert summary["all_finite"] and summary["within_limits"]
    assert "Best tracking per case" in (out / "robustness.md").read_text()
    capsys.readouterr()


@pytest.mark.parametrize("attach", [0.0, 0.25, 0.3])   # 0.25 s is a chunk boundary
def test_payload_changes_the_motion_from_its_attach_time(attach):
    scenario = load_scenario()
    nominal = simulate(scenario, "pid-antiwindup", duration_s=0.6)
    scenario.payload.mass_kg, scenario.payload.attach_time_s = 2.0, attach
    loaded = simulate(scenario, "pid-antiwindup", duration_s=0.6)
    before = loaded.t < attach
    np.testing.assert_allclose(loaded["q"][before], nominal["q"][before], atol=1e-9)
    assert np.max(np.abs(loaded["q"] - nominal["q"])) > 1e-3
