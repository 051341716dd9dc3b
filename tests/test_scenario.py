import math

import pytest
from helpers import paper_gains

from satrise_drake.assembly import load_scenario, shipped_scenarios
from satrise_drake.assembly.experiment import build_experiment


def test_default_scenario_is_the_paper_experiment():
    scenario = load_scenario()
    assert "paper-experiment" in shipped_scenarios()
    assert scenario.initial_position_deg == [360.0, -180.0]
    assert scenario.torque_limits_nm == [60.0, 15.0]
    assert scenario.duration_s == 30.0 and scenario.steady_state_from_s == 10.0
    g = scenario.controllers["saturated-rise"].gains
    assert (g.gamma1, g.gamma2, g.beta) == ([52.0, 13.0], [22.0, 19.0], [3.8, 3.8])
    assert (g.alpha1, g.alpha2, g.alpha3) == ([6.2, 6.0], [8.0, 11.0], [45.0, 45.0])
    assert math.isinf(scenario.controllers["saturated-rise"].projection.v_bound)


def write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return str(path)


def test_user_file_overrides_defaults(tmp_path):
    scenario = load_scenario(write(
        tmp_path, "duration_s: 2.5\ncontrollers:\n  saturated-rise:\n    sign_mode: plain\n"))
    assert scenario.duration_s == 2.5 and scenario.controllers["saturated-rise"].sign_mode == "plain"
    # What the file leaves out: the paper's arm, starting at rest on the trajectory's start
    # (q_d(0) = 0 under the ramp), without friction; no other controller's block; no gains
    # (they are the arm's: `design` proposes them, and simulate refuses to run without).
    assert scenario.initial_position_deg == [0.0, 0.0]
    assert scenario.initial_velocity_deg_s == [0.0, 0.0]
    assert scenario.friction.coulomb_nm == [0.0, 0.0] and scenario.friction.is_none
    assert list(scenario.controllers) == ["saturated-rise"] and scenario.sensors == {}
    assert not scenario.controllers["saturated-rise"].gains.given
    with pytest.raises(ValueError, match=r"has no gains, the arm 'two_link_arm.urdf' has 2 "
                                         r"joints: `satrise-drake design --scenario"):
        build_experiment(scenario)


THREE_LINKS = """model: three_link_arm.urdf
trajectory: {offset_deg: [10, 20, 30], amplitude_deg: [5, 5, 5], frequency_rad_s: [1, 1, 1],
             ramp_per_s3: [1, 1, 1]}
torque_limits_nm: [20, 10, 5]
controllers:
  saturated-rise:
    gains: {alpha1: [6, 6, 6], alpha2: [8, 8, 8], alpha3: [45, 45, 45], gamma1: [40, 40, 40],
            gamma2: [20, 20, 20], beta: [3, 3, 3]}
"""


def test_a_scenario_of_another_arm_states_only_what_it_runs(tmp_path):
    """Per-joint fields follow the model's joints: friction none, at rest, from q_d(0)."""
    scenario = load_scenario(write(tmp_path, THREE_LINKS))
    assert scenario.num_joints == 3
    assert scenario.friction.coulomb_nm == [0.0] * 3
    assert scenario.friction.coulomb_sharpness_s_per_rad == [20.0] * 3  # the default rate
    assert scenario.initial_velocity_deg_s == [0.0] * 3
    # Section VI's form starts at q_d(0) = 0 (its ramp 1 - exp(-c t^3) is 0 at t = 0).
    assert scenario.initial_position_deg == [0.0] * 3
    partial = THREE_LINKS + "friction: {coulomb_nm: [0.1, 0.2, 0.3]}\n"
    friction = load_scenario(write(tmp_path, partial)).friction
    assert friction.coulomb_nm == [0.1, 0.2, 0.3] and friction.viscous_nm_s_per_rad == [0.0] * 3


def test_a_scenario_without_a_trajectory_holds_the_arm_at_home(tmp_path):
    """No field of the paper's two-joint trajectory leaks into another arm's: left out, the
    trajectory holds the home pose; an amplitude alone asks for its frequency by name."""
    lines = THREE_LINKS.splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith("trajectory"))
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith(" "))
    held = load_scenario(write(tmp_path, "".join(lines[:start] + lines[end:])))
    assert held.trajectory.amplitude_deg == [0.0] * 3 and held.trajectory.offset_deg == [0.0] * 3
    text = "".join(lines[:start] + lines[end:]) + "trajectory: {amplitude_deg: [5, 5, 5]}\n"
    with pytest.raises(ValueError, match=r"trajectory 'frequency_rad_s' must be given with "
                                         r"'amplitude_deg'"):
        load_scenario(write(tmp_path, text))


@pytest.mark.parametrize("drop, match", [
    # The model gives its joints no effort limit (the paper's arm gives them: 60 and 15 N m).
    ("torque_limits_nm", (r"scenario 'torque_limits_nm': the model 'three_link_arm.urdf' "
                          r"gives joint 'joint0' no effort limit; set torque_limits_nm")),
])
def test_what_has_no_meaning_for_another_arm_is_asked_for_by_name(tmp_path, drop, match):
    lines = THREE_LINKS.splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith(drop))
    end = next((i for i in range(start + 1, len(lines)) if not lines[i].startswith(" ")),
               len(lines))
    with pytest.raises(ValueError, match=match):
        load_scenario(write(tmp_path, "".join(lines[:start] + lines[end:])))


def test_a_block_of_a_controller_that_does_not_apply_is_refused(tmp_path):
    text = THREE_LINKS + "  adaptive-bounded: {}\n"
    with pytest.raises(ValueError, match=r"scenario 'controllers.adaptive-bounded': the adaptive "
                                         r"law has the planar two-link arm's regressor"):
        load_scenario(write(tmp_path, text))


@pytest.mark.parametrize("text, match", [
    ("saturated_rise:\n  sign_mode: plain\n",
     r"'saturated_rise' is a controller's block: write it under 'controllers:'"),
    ("sensor_fault: {position_freeze_start_s: 1.0}\n", r"'sensor_fault' is now sensors:"),
    ("control_period_s: 0.001\nsensors: {encoder_counts_per_rev: 614400}\n",
     r"the sensors are blocks by name now"),
    ("controllers: {computed-torque: {}}\n", r"unknown controller 'computed-torque'"),
    ("sensors: {gyro: {}}\n", r"unknown sensor 'gyro'"),
])
def test_the_earlier_format_and_unknown_blocks_are_named(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        load_scenario(write(tmp_path, text))


@pytest.mark.parametrize("text, match", [
    ("durration_s: 3\n", "durration_s"),
    ("duration_s: fast\n", "duration_s"),
    ("duration_s: -1\n", "'duration_s' must be positive"),
    (paper_gains(gamma1=[52.0]),
     "scenario 'controllers.saturated-rise': gain 'gamma1' has 1 entries, the other gains 2"),
    (paper_gains(beta=[3.8, -3.8]), "gain 'beta' must be positive"),
    ("controllers:\n  saturated-rise:\n    gains:\n      beta: [3.8, 3.8]\n",
     "gains 'alpha1', 'alpha2', 'alpha3', 'gamma1', 'gamma2' are not given: give all six"),
    ("initial_position_deg: [.nan, 0.0]\n", "initial_position_deg"),
    ("simulation:\n  simulator:\n    max_step_size: 0\n", "simulation.simulator.max_step_size"),
    ("controllers:\n  saturated-rise:\n    sign_mode: sometimes\n", "sign_mode"),
])
def test_bad_scenarios_are_rejected_by_field(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        load_scenario(write(tmp_path, text))


def test_unknown_scenario_name():
    with pytest.raises(ValueError, match="unknown scenario 'nope'"):
        load_scenario("nope")


def test_every_shipped_scenario_loads():
    names = set(shipped_scenarios())
    assert {"paper-experiment", "paper-experiment-hardware",
            "paper-experiment-sharp-friction"} <= names
    assert not any("cases" in name for name in names)
    for name in names:
        assert load_scenario(name).name == name
    default, sharp = load_scenario(), load_scenario("paper-experiment-sharp-friction")
    hardware = load_scenario("paper-experiment-hardware")
    assert default.friction.coulomb_sharpness_s_per_rad == [5.0, 5.0]
    assert hardware.friction == default.friction  # the hardware scenario is the same arm
    assert sharp.friction.coulomb_sharpness_s_per_rad == [20.0, 20.0]
    assert sharp.friction.coulomb_nm == default.friction.coulomb_nm


def test_numbers_in_exponent_form_are_numbers(tmp_path):
    """YAML 1.2 (and Drake's reader) read 1e-3 as a float; YAML 1.1 would read a string."""
    path = tmp_path / "s.yaml"
    path.write_text("control_period_s: 1e-3\nduration_s: 2E1\nsteady_state_from_s: 5\n"
                    "payload:\n  mass_kg: .3e0\n")
    scenario = load_scenario(str(path))
    assert (scenario.control_period_s, scenario.duration_s, scenario.payload.mass_kg) == \
        (0.001, 20.0, 0.3)


def test_disturbance_phases_load_and_a_wrong_length_is_refused(tmp_path, capsys):
    from helpers import run_cli

    block = ("disturbance:\n  sine_amplitude_nm: [3.0, 0.3]\n  sine_frequency_rad_s: [5.0, 7.0]\n"
             "  sine_phase_rad: {}\n")
    scenario = load_scenario(write(tmp_path, block.format("[0.0, 1.5707963267948966]")))
    assert scenario.disturbance.sine_phase_rad == [0.0, math.pi / 2]
    assert load_scenario(write(tmp_path, block.format("[]"))).disturbance.sine_phase_rad == []
    for phases, message in (("[0.5]", "'sine_phase_rad' must hold 2 finite numbers; got [0.5]"),
                            ("[0.5, .nan]", "'sine_phase_rad' must hold 2 finite numbers"),
                            ("zero", "'disturbance.sine_phase_rad' must be a list of numbers")):
        path = write(tmp_path, block.format(phases))
        with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
            load_scenario(path)
        out = tmp_path / "out"
        assert run_cli(["simulate", "--scenario", path, "--out", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "sine_phase_rad" in err, err
        assert not out.exists()
    with pytest.raises(ValueError, match="'sine_phase_rad' is the phase of a sine"):
        load_scenario(write(tmp_path, "disturbance:\n  sine_phase_rad: [0.1, 0.2]\n"))


def test_torque_limits_above_the_models_effort_limits_are_refused(tmp_path):
    """Drake's plant clamps its actuation at the joints' effort limits (60 and 15 N m on the
    paper's arm): a larger torque limit would be one the loop never has."""
    with pytest.raises(ValueError, match=r"'torque_limits_nm': 80 N m for joint 'joint1' is "
                                         r"above its actuator's effort limit in "
                                         r"'two_link_arm.urdf', 60 N m \(the plant clamps"):
        load_scenario(write(tmp_path, "torque_limits_nm: [80, 15]\n"))
    assert load_scenario(write(tmp_path, "torque_limits_nm: [50, 15]\n")).torque_limits_nm == [
        50.0, 15.0]
