"""The next arm a user brings, as generated descriptions: stiff joint damping on a light
link, a scenario without gains, locked joints of every kind, geometry as real descriptions
write it, what Drake leaves out, and the edges found on the way."""

import json
import math

import numpy as np
import pytest
from helpers import paper_gains, run_cli
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.assembly.arm import ModelOptions, load_arm, model_facts
from satrise_drake.assembly.experiment import build_experiment
from satrise_drake.assembly.scenario import apply_overrides, load_scenario
from satrise_drake.runs.integration import (
    EXPLICIT_BOUNDS,
    STIFF_SCHEMES,
    arm_stiffness,
    choose_integration,
)
from satrise_drake.runs.simulate import simulate

OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


def damped_arm(folder, *, damping=(0.5, 0.2), wrist_izz=2e-5, extras=""):
    """A vertical-axis two-link arm whose second link is a light wrist (``wrist_izz`` kg m^2
    about its axis) with joint damping: I/d about 1e-4 s, far below the 0.5 ms switch
    resolution. Its visual meshes are relative paths, a material is defined twice alike,
    and a transmission carries drake: elements without their xmlns."""
    (folder / "meshes").mkdir(exist_ok=True)
    (folder / "meshes" / "box.obj").write_text(OBJ)
    text = f"""<?xml version="1.0"?>
<robot name="wristy">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.15 0 0"/><mass value="2"/>
      <inertia ixx="0.002" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="meshes/box.obj" scale="0.3 0.05 0.05"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
    <collision><geometry><mesh filename="meshes/box.obj"/></geometry></collision>
  </link>
  <link name="wrist">
    <inertial><mass value="0.1"/>
      <inertia ixx="{wrist_izz}" iyy="{wrist_izz}" izz="{wrist_izz}" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><mesh filename="./meshes/box.obj" scale="0.05 0.05 0.05"/></geometry>
      <material name="grey"/></visual>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit effort="20" lower="-3" upper="3" velocity="4"/>
    <dynamics damping="{damping[0]}" friction="0.4"/></joint>
  <joint name="wrist_joint" type="revolute"><parent link="upper"/><child link="wrist"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit effort="2" lower="-3" upper="3" velocity="6"/>
    <dynamics damping="{damping[1]}"/></joint>
  <transmission name="t0"><type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder"/><actuator name="m0"><mechanicalReduction>50</mechanicalReduction>
    </actuator></transmission>
  {extras}
</robot>
"""
    path = folder / "wristy.urdf"
    path.write_text(text)
    return path


def scenario_text(model, *, gains="", extra=""):
    return (f"name: wristy\nmodel: {model}\nduration_s: 2.0\nsteady_state_from_s: 1.0\n"
            "damping_feedforward: true\n"
            "trajectory: {amplitude_deg: [20, 20], frequency_rad_s: [1, 1], "
            "ramp_per_s3: [1, 1]}\nsimulation: {switch_resolution_s: 5.0e-4}\n" + gains + extra)


@pytest.fixture
def wristy(tmp_path):
    model = damped_arm(tmp_path)
    path = tmp_path / "wristy.yaml"
    path.write_text(scenario_text(model))
    return path


def test_stiff_damping_on_a_light_link_runs_with_an_implicit_scheme_said_in_the_summary(
        wristy, tmp_path, capsys):
    """I/d ~ 1e-4 s with a 0.5 ms least step: runge_kutta3 is driven unstable at its least
    step (the run would end in NaN); the package integrates it with an implicit scheme in
    both loops, says which in summary.json, and the run stays within a tight reference."""
    scenario = load_scenario(str(wristy))
    stiffness = arm_stiffness(scenario)
    assert stiffness.joint == "wrist_joint"
    assert stiffness.rate_per_s * 5e-4 > 1.5 * EXPLICIT_BOUNDS["runge_kutta3"]
    assert run_cli(["design", "--scenario", str(wristy), "--margin-points", "0",
                    "--out", str(tmp_path / "d"), "--quiet"]) == 0
    gains = str(tmp_path / "d" / "gains.yaml")
    for period, scheme in ((0.0, STIFF_SCHEMES["witness"]), (1e-3, STIFF_SCHEMES["sampled"])):
        out = tmp_path / f"run{period}"
        assert run_cli(["simulate", "--scenario", str(wristy), "--gains", gains, "--set",
                        f"control_period_s={period}", "--duration", "0.6", "--steady-from",
                        "0.3", "--out", str(out), "--quiet"]) == 0, capsys.readouterr().err
        summary = json.loads((out / "summary.json").read_text())
        assert summary["all_finite"] and summary["integration"]["scheme"] == scheme
        assert summary["integration"]["choice"] == "stiff"
        assert "wrist_joint" in summary["integration"]["reason"]
        assert summary["joint_names"] == ["shoulder", "wrist_joint"]
    # Against a reference that resolves the mode with an explicit scheme (steps of 1e-5 s).
    designed = apply_overrides(scenario, {"controllers": {"saturated-rise": {
        "gains": load_scenario_gains(gains)}}})
    designed = designed.with_run_window(0.4, 0.2)
    run = simulate(designed)
    reference = simulate(apply_overrides(designed, {"simulation": {
        "switch_resolution_s": 1e-5, "simulator": {"accuracy": 1e-6}}}))
    assert reference.summary.integration["scheme"] == "runge_kutta3"
    deviation = np.degrees(np.abs(run["q"] - reference["q"])).max()
    assert deviation < 0.05, deviation


def load_scenario_gains(path):
    import yaml

    return yaml.safe_load(open(path))["saturated-rise"]["gains"]


def test_as_given_refuses_the_stiff_arm_naming_joint_damping_inertia_and_setting(wristy):
    scenario = apply_overrides(load_scenario(str(wristy)),
                               {"simulation": {"stiffness": "as-given"}})
    with pytest.raises(ValueError, match=r"joint 'wrist_joint': viscous 0\.2 N m s/rad on "
                                         r"2e-05 kg m\^2, a time constant of .* set "
                                         r"simulation\.stiffness: auto"):
        choose_integration(scenario)


def test_a_mode_no_scheme_integrates_is_refused_before_the_design(tmp_path, capsys):
    model = damped_arm(tmp_path, damping=(0.5, 1.0), wrist_izz=2e-6)
    path = tmp_path / "s.yaml"
    path.write_text(scenario_text(model))
    assert run_cli(["design", "--scenario", str(path), "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "joint 'wrist_joint': damping 1 N m s/rad on 2e-06 kg m^2" in err[0]
    assert "rotor_inertia_kg_m2" in err[0]
    assert not (tmp_path / "d").exists()


THREE_JOINT_GAINS = ("controllers:\n  saturated-rise:\n    gains: {alpha1: [6, 6, 6], alpha2: "
                     "[8, 8, 8], alpha3: [45, 45, 45], gamma1: [52, 13, 13], gamma2: [22, 19, "
                     "19], beta: [3.8, 3.8, 3.8]}\n")


@pytest.mark.parametrize("gains, held", [("", "no gains"),
                                         (THREE_JOINT_GAINS, "gains for 3 joints")])
def test_a_block_without_gains_is_what_design_starts_from(wristy, tmp_path, capsys, gains,
                                                          held):
    """No gains, or another arm's: loading is fine, design proposes, simulate and compare
    refuse in one line pointing to design."""
    path = tmp_path / "g.yaml"
    path.write_text(wristy.read_text() + gains)
    scenario = load_scenario(str(path))  # no refusal here
    with pytest.raises(ValueError, match=rf"has {held}, the arm 'wristy.urdf' has 2 "
                                         r"joints: `satrise-drake design"):
        build_experiment(scenario)
    for command in ("simulate", "compare"):
        code = run_cli([command, "--scenario", str(path), "--out", str(tmp_path / "o"),
                        "--quiet"])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and "satrise-drake design" in err[0], err
        assert not (tmp_path / "o").exists()
    assert run_cli(["design", "--scenario", str(path), "--margin-points", "0", "--out",
                    str(tmp_path / "d"), "--quiet"]) == 0
    proposal = json.loads((tmp_path / "d" / "design.json").read_text())
    assert len(proposal["gains"]["gamma1"]) == 2


def test_design_with_margin_points_0_and_with_its_margins_check(wristy, tmp_path):
    from satrise_drake.runs.design import DesignSettings, design

    scenario = load_scenario(str(wristy))
    quick = design(scenario, DesignSettings(margin_points=0))
    assert quick.diagram_phase_margin_deg is None and quick.saturated_at_s is None
    checked = design(scenario, DesignSettings(margin_points=2))
    assert len(checked.diagram_phase_margin_deg) == 2
    assert checked.saturated_at_s == [[], []]  # the designed loop is not at its bound
    assert checked.joint_names == ["shoulder", "wrist_joint"]
    # The wrist's damping is a pole of its loop, designed with it; the trajectory's demand
    # on the law (its damping compensated by the feedforward) is gamma1's floor.
    assert checked.viscous_pole_per_s[1] > 1e3
    assert np.all(np.asarray(checked.gains.gamma1) >= 1.5 * checked.nd.demand * (1 - 1e-3))


def test_the_damping_enters_the_bounds_on_n_d_and_the_demand(wristy):
    """h of (18) takes the plant's force elements: with the damping feedforward off, the
    wrist's demand is its damping on its inertia times the desired speed (to the grid)."""
    from satrise_drake.assembly.disturbance_bounds import nd_bounds
    from satrise_drake.systems.trajectory import DesiredTrajectory

    scenario = apply_overrides(load_scenario(str(wristy)), {"damping_feedforward": False})
    bounds = nd_bounds(scenario)
    on = nd_bounds(load_scenario(str(wristy)))
    plant = scenario.load_arm()
    context = plant.CreateDefaultContext()
    times = np.arange(0.0, scenario.duration_s, 1e-3)
    d = DesiredTrajectory(scenario.trajectory).derivatives_at(times, 2)
    demand = np.zeros(2)
    for k in range(len(times)):
        plant.SetPositions(context, d[k, 0])
        plant.SetVelocities(context, d[k, 1])
        force = -plant.CalcBiasTerm(context) - np.array([0.5, 0.2]) * d[k, 1]
        h = np.linalg.solve(plant.CalcMassMatrix(context), force)
        demand = np.maximum(demand, np.abs(d[k, 2] - h))
    np.testing.assert_allclose(bounds.demand, 1.02 * demand, rtol=2e-3)
    assert bounds.demand[1] > 100 * on.demand[1]  # the feedforward takes it off the law


def test_locking_a_joint_puts_its_child_where_the_joint_at_that_position_does(tmp_path):
    """Revolute (continuous too), prismatic and screw joints welded at a position: the
    child's pose equals the unlocked joint's at that position (not its mirror)."""
    text = (
        "<robot name='r'><link name='world'/>"
        + "".join(f"<link name='l{i}'><inertial><origin xyz='0.1 0.02 0'/><mass value='1'/>"
                  "<inertia ixx='0.01' iyy='0.01' izz='0.01' ixy='0' ixz='0' iyz='0'/>"
                  "</inertial></link>" for i in range(4))
        + "<joint name='a' type='revolute'><parent link='world'/><child link='l0'/>"
          "<axis xyz='0 0 1'/><limit effort='1' lower='-3' upper='3' velocity='1'/></joint>"
          "<joint name='b' type='continuous'><parent link='l0'/><child link='l1'/>"
          "<origin xyz='0.2 0 0' rpy='0.3 0 0'/><axis xyz='0 0.6 0.8'/></joint>"
          "<joint name='c' type='prismatic'><parent link='l1'/><child link='l2'/>"
          "<origin xyz='0.2 0 0'/><axis xyz='1 0 0'/>"
          "<limit effort='1' lower='-1' upper='1' velocity='1'/></joint>"
          "<joint name='d' type='revolute'><parent link='l2'/><child link='l3'/>"
          "<origin xyz='0.2 0 0'/><axis xyz='0 1 0'/>"
          "<limit effort='1' lower='-3' upper='3' velocity='1'/></joint>"
          "</robot>")
    path = tmp_path / "r.urdf"
    path.write_text(text)
    free = load_arm(str(path))
    locks = {"b": 35.0, "c": 0.12, "d": -70.0}
    locked = load_arm(str(path), options=ModelOptions(locked_joints=locks))
    assert locked.num_velocities() == 1
    free_context, locked_context = free.CreateDefaultContext(), locked.CreateDefaultContext()
    for q0 in (0.0, 0.7):
        free.SetPositions(free_context, [q0, math.radians(35.0), 0.12, math.radians(-70.0)])
        locked.SetPositions(locked_context, [q0])
        for body in ("l1", "l2", "l3"):
            np.testing.assert_allclose(
                locked.EvalBodyPoseInWorld(locked_context, locked.GetBodyByName(body))
                .GetAsMatrix4(),
                free.EvalBodyPoseInWorld(free_context, free.GetBodyByName(body)).GetAsMatrix4(),
                atol=1e-12)
    with pytest.raises(ValueError, match=r"joint 'a_locked'|is fixed already"):
        load_arm(str(path), options=ModelOptions(locked_joints={"a": 1.0, "a_locked": 0.0}))


def test_geometry_loads_as_drakes_parser_loads_the_file(tmp_path):
    """Relative mesh paths (also ./), a material defined twice alike, drake: elements without
    their xmlns, collision meshes left out: the scene graph takes the visuals; Drake's
    reading of the file's drake:rotor_inertia is kept."""
    model = damped_arm(tmp_path, extras="<transmission name='t1'><type>transmission_interface/"
                                         "SimpleTransmission</type><joint name='wrist_joint'/>"
                                         "<actuator name='m1'><drake:rotor_inertia value='1e-5'/>"
                                         "<drake:gear_ratio value='20'/></actuator>"
                                         "</transmission>")
    builder = DiagramBuilder()
    plant = load_arm(str(model), builder)
    builder.Build().CreateDefaultContext()
    assert plant.num_collision_geometries() == 0
    assert len(plant.GetVisualGeometriesForBody(plant.GetBodyByName("wrist"))) == 1
    # The reflected inertia rho G^2 = 1e-5 * 400 on the wrist's diagonal of M(q), against
    # the same arm without that transmission.
    (tmp_path / "plain").mkdir()
    bare = load_arm(str(damped_arm(tmp_path / "plain")))
    context, bare_context = plant.CreateDefaultContext(), bare.CreateDefaultContext()
    difference = plant.CalcMassMatrix(context) - bare.CalcMassMatrix(bare_context)
    np.testing.assert_allclose(difference, np.diag([0.0, 4e-3]), atol=1e-12)
    from satrise_drake.outputs.animation import check_html_geometry

    check_html_geometry(str(model))
    conflicting = tmp_path / "clash.urdf"
    conflicting.write_text(model.read_text().replace(
        '<material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>',
        '<material name="grey"><color rgba="0.9 0.1 0.1 1"/></material></visual>'))
    with pytest.raises(ValueError, match=r"--html: .*Material 'grey' was previously defined"):
        check_html_geometry(str(conflicting))


def test_what_drake_leaves_out_is_said_per_joint(tmp_path, capsys):
    model = damped_arm(tmp_path, extras="<joint name='finger' type='revolute'><parent "
                                         "link='wrist'/><child link='tip'/><axis xyz='0 0 1'/>"
                                         "<limit effort='1' lower='-1' upper='1' velocity='1'/>"
                                         "<mimic joint='wrist_joint' multiplier='2'/></joint>"
                                         "<link name='tip'><inertial><mass value='0.01'/>"
                                         "<inertia ixx='1e-6' iyy='1e-6' izz='1e-6' ixy='0' "
                                         "ixz='0' iyz='0'/></inertial></link>")
    notes = model_facts(str(model), ModelOptions(locked_joints={"finger": 0.0})).notes
    assert any("'shoulder': its transmission's mechanical reduction 50 is ignored" in n
               for n in notes)
    assert any("'shoulder': its <dynamics friction> 0.4 is ignored" in n for n in notes)
    assert any("'finger' mimics 'wrist_joint' (multiplier 2" in n and "it is locked" in n
               for n in notes)
    path = tmp_path / "n.yaml"
    path.write_text(scenario_text(model, extra="model_options: {locked_joints: {finger: 0}}\n"))
    assert run_cli(["design", "--scenario", str(path), "--margin-points", "0", "--out",
                    str(tmp_path / "d"), "--quiet"]) == 0
    assert run_cli(["simulate", "--scenario", str(path), "--gains",
                    str(tmp_path / "d" / "gains.yaml"), "--duration", "0.1", "--steady-from",
                    "0.05", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["model_notes"] == list(notes)
    assert "model: joint 'shoulder': its transmission" in capsys.readouterr().err


def test_a_massless_link_is_named(tmp_path, capsys):
    text = damped_arm(tmp_path).read_text()
    light = tmp_path / "light.urdf"
    light.write_text(text.replace('<inertial><mass value="0.1"/>', "<inertial><mass value='0'/>")
                     .replace('izz="2e-05"', 'izz="0"').replace('ixx="2e-05"', 'ixx="0"')
                     .replace('iyy="2e-05"', 'iyy="0"'))
    path = tmp_path / "s.yaml"
    path.write_text(scenario_text(light))
    for command in (["design", "--margin-points", "0"], ["robot", "--duration", "0.1"]):
        code = run_cli([command[0], "--scenario", str(path), *command[1:]]
                       + (["--out", str(tmp_path / "d")] if command[0] == "design" else []))
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1, err
        assert "joint 'wrist_joint' moves no inertia: body 'wrist'" in err[0]


@pytest.mark.parametrize("rows, match", [
    ("0, 0, 0\n1e300, 10, 10\n", r"'waypoint_times_s' must end by 1e\+06 s"),
    ("0, 0, 0\n1e-300, 10, 10\n2, 0, 0\n", r"at least 1e-06 s apart; waypoints 0 and 1"),
    ("0, 0, 0\n1, 1e300, 10\n", r"'waypoint_positions_deg' must be within \+-1e\+06 deg"),
    ("0, 0, 0\n2e6, 10, 10\n", r"'waypoint_times_s' must end by 1e\+06 s"),
])
def test_waypoints_drakes_spline_cannot_take_are_refused_first(tmp_path, capsys, rows, match):
    (tmp_path / "w.csv").write_text(rows)
    path = tmp_path / "s.yaml"
    path.write_text("waypoints_file: w.csv\n" + paper_gains())
    for command in ("simulate", "design"):
        code = run_cli([command, "--scenario", str(path), "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and re_search(match, err[0]), err


def re_search(pattern, text):
    import re

    return re.search(pattern, text) is not None


@pytest.mark.parametrize("option", [["--max-crossover", "1e-300"], ["--max-crossover", "1e300"],
                                    ["--bandwidth", "1e-300", "1"], ["--bandwidth", "1e300", "1"]])
def test_design_bandwidths_out_of_range_are_one_line(tmp_path, capsys, option):
    code = run_cli(["design", "--margin-points", "0", *option, "--out", str(tmp_path / "d")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "from 0.1 to 10000 rad/s" in err[0], err


def test_a_screenshots_default_timeout_follows_the_pages_size(tmp_path):
    from satrise_drake.outputs.browser import TIMEOUT_BASE_S, TIMEOUT_PER_MB_S, default_timeout

    page = tmp_path / "p.html"
    page.write_bytes(b"x" * 5_000_000)
    assert default_timeout(str(page)) == pytest.approx(TIMEOUT_BASE_S + 5 * TIMEOUT_PER_MB_S)


def test_a_pose_for_the_base_is_drakes_transform(tmp_path):
    model = damped_arm(tmp_path)
    path = tmp_path / "s.yaml"
    path.write_text(scenario_text(model, extra="model_options: {base: {pose: {translation: "
                                               "[0, 0, 0.5], rotation: !Rpy {deg: [0, 0, 90]}}}}\n"))
    scenario = load_scenario(str(path))
    plant = scenario.load_arm()
    pose = plant.EvalBodyPoseInWorld(plant.CreateDefaultContext(), plant.GetBodyByName("base"))
    expected = RigidTransform(RotationMatrix.MakeZRotation(math.pi / 2), [0, 0, 0.5])
    np.testing.assert_allclose(pose.GetAsMatrix4(), expected.GetAsMatrix4(), atol=1e-12)
    old = tmp_path / "old.yaml"
    old.write_text(scenario_text(model, extra="model_options: {base: {xyz_m: [0, 0, 0.5]}}\n"))
    with pytest.raises(ValueError, match=r"'model_options.base.pose', Drake's schema Transform"):
        load_scenario(str(old))
