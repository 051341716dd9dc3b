"""Published arms loaded as shipped (example-robot-data's Panda and UR5): the loader's
options against Drake's own plant built by hand, the model's limits, gravity and its
feedforward, the torque budget of the proposed gains, and the refusals."""

import math
import os
import re

import numpy as np
import pytest
from helpers import published_robots, run_cli
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import WeldJoint
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.assembly.arm import BaseWeld, ModelOptions, load_arm, model_facts
from satrise_drake.assembly.scenario import apply_overrides, load_scenario
from satrise_drake.assembly.torque_budget import configuration_range, torque_budget
from satrise_drake.systems.inertia_shaping import InertiaShaping

PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
UR5 = "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
PANDA_EFFORTS = [87.0] * 4 + [12.0] * 3


def panda_by_hand(robots, *, builder=None, pose=None):
    """The Panda as a Drake user builds it without this package: a package map, the
    parser (not strict: the URDF's safety_controller tags are warnings), the base welded,
    the mimic constraint removed and the fingers welded shut, one actuator per arm joint
    with the URDF's effort limit (the URDF has no transmissions)."""
    if builder is not None:
        plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    else:
        plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    packages = PackageMap.MakeEmpty()
    packages.Add("example-robot-data", os.path.dirname(robots))
    parser.package_map().AddMap(packages)
    parser.AddModels(os.path.join(robots, "panda_description", "urdf", "panda.urdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("panda_link0"),
                     pose or RigidTransform())
    for constraint in plant.GetConstraintIds():
        plant.RemoveConstraint(constraint)
    for name in FINGERS:
        joint = plant.GetJointByName(name)
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.AddJoint(WeldJoint(f"{name}_weld", parent, child, RigidTransform()))
    for i, effort in enumerate(PANDA_EFFORTS):
        plant.AddJointActuator(f"a{i}", plant.GetJointByName(f"panda_joint{i + 1}"), effort)
    plant.Finalize()
    return plant


def test_the_panda_loads_as_published_and_matches_the_plant_built_by_hand():
    robots = published_robots()
    pose = RigidTransform(RollPitchYaw(np.radians([0.0, 0.0, 30.0])), [0.1, -0.2, 0.3])
    base = BaseWeld(pose=Transform(translation=[0.1, -0.2, 0.3]))
    base.pose.set_rotation_rpy_deg([0.0, 0.0, 30.0])
    options = ModelOptions(locked_joints=FINGERS, base=base)
    ours, theirs = load_arm(PANDA, options=options), panda_by_hand(robots, pose=pose)
    assert ours.num_velocities() == theirs.num_velocities() == 7
    assert ours.num_actuators() == 7
    efforts = [ours.get_joint_actuator(i).effort_limit() for i in ours.GetJointActuatorIndices()]
    assert efforts == PANDA_EFFORTS
    ours_context, theirs_context = ours.CreateDefaultContext(), theirs.CreateDefaultContext()
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = rng.uniform(ours.GetPositionLowerLimits(), ours.GetPositionUpperLimits())
        ours.SetPositions(ours_context, q)
        theirs.SetPositions(theirs_context, q)
        np.testing.assert_allclose(ours.CalcMassMatrix(ours_context),
                                   theirs.CalcMassMatrix(theirs_context), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(ours.CalcGravityGeneralizedForces(ours_context),
                                   theirs.CalcGravityGeneralizedForces(theirs_context),
                                   rtol=1e-12, atol=1e-12)
        hand = ours.EvalBodyPoseInWorld(ours_context, ours.GetBodyByName("panda_hand"))
        hand_by_hand = theirs.EvalBodyPoseInWorld(theirs_context,
                                                  theirs.GetBodyByName("panda_hand"))
        np.testing.assert_allclose(hand.GetAsMatrix4(), hand_by_hand.GetAsMatrix4(), atol=1e-12)
    base = ours.EvalBodyPoseInWorld(ours_context, ours.GetBodyByName("panda_link0"))
    np.testing.assert_allclose(base.GetAsMatrix4(), pose.GetAsMatrix4(), atol=1e-14)
    # The model's limits, as the facts a scenario is checked against.
    facts = model_facts(PANDA, ModelOptions(locked_joints=FINGERS))
    assert facts.effort_limit == tuple(PANDA_EFFORTS)
    assert facts.position_upper[3] == pytest.approx(-0.0698)
    assert facts.velocity_limit[:4] == (2.175,) * 4


def test_a_plant_in_a_diagram_drops_the_collisions_and_keeps_the_visuals():
    robots = published_robots()
    builder = DiagramBuilder()
    ours = load_arm(PANDA, builder, ModelOptions(locked_joints=FINGERS))
    theirs_builder = DiagramBuilder()
    with pytest.raises(RuntimeError, match="MakeConvexHull only applies to .obj"):
        # Drake itself stops at the Panda's STL collision meshes in a scene graph.
        panda_by_hand(robots, builder=theirs_builder)
        theirs_builder.Build().CreateDefaultContext()
    assert ours.num_collision_geometries() == 0
    visuals = sum(len(ours.GetVisualGeometriesForBody(ours.get_body(i)))
                  for i in ours.GetBodyIndices(ours.GetModelInstanceByName("panda")))
    assert visuals >= 10  # link0..link7, the hand and the fingers
    builder.Build().CreateDefaultContext()
    with_collisions = load_arm(PANDA, None, ModelOptions(locked_joints=FINGERS, collisions=True))
    assert with_collisions.num_velocities() == 7  # without a scene graph nothing is registered


def test_a_package_map_from_the_options_and_from_package_xml(tmp_path):
    """A description whose meshes are package:// URIs of its own package, found by the
    package.xml above it or given by name, and one whose package is unknown."""
    package = tmp_path / "my_arm_description"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "meshes" / "box.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    (package / "package.xml").write_text(
        "<package format='3'><name>my_arm</name><version>1.0.0</version>"
        "<description>x</description><maintainer email='a@b.c'>a</maintainer>"
        "<license>BSD</license></package>")
    urdf = package / "urdf" / "arm.urdf"
    urdf.write_text(
        "<robot name='arm'><link name='world'/><link name='l'><inertial><mass value='1'/>"
        "<inertia ixx='0.1' iyy='0.1' izz='0.1' ixy='0' ixz='0' iyz='0'/></inertial>"
        "<visual><geometry><mesh filename='package://my_arm/meshes/box.obj'/></geometry>"
        "</visual></link><joint name='j' type='revolute'><parent link='world'/>"
        "<child link='l'/><axis xyz='0 0 1'/><limit effort='5' lower='-1' upper='1' "
        "velocity='2'/></joint></robot>")
    builder = DiagramBuilder()
    plant = load_arm(str(urdf), builder)  # package.xml above the file names my_arm
    assert plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).effort_limit() == 5.0
    elsewhere = tmp_path / "elsewhere.urdf"
    elsewhere.write_text(urdf.read_text())
    with pytest.raises(ValueError, match="cannot load model .*my_arm"):
        load_arm(str(elsewhere), DiagramBuilder())
    load_arm(str(elsewhere), DiagramBuilder(), ModelOptions(packages={"my_arm": str(package)}))
    # In a scenario file, a package folder is relative to the file.
    scenario_file = tmp_path / "arm.yaml"
    scenario_file.write_text(
        "name: arm\nmodel: elsewhere.urdf\nmodel_options: {packages: {my_arm: "
        "my_arm_description}}\ntrajectory: {offset_deg: [0], amplitude_deg: [10], "
        "frequency_rad_s: [1], ramp_per_s3: [1]}\n")
    scenario = load_scenario(str(scenario_file))
    assert scenario.model_options.packages == {"my_arm": str(package)}
    assert scenario.torque_limits_nm == [5.0]  # the URDF's effort limit
    with pytest.raises(ValueError, match=r"no package 'nowhere' is known"):
        load_arm("package://nowhere/arm.urdf")


@pytest.mark.parametrize("options, match", [
    (ModelOptions(locked_joints={"panda_finger_joint9": 0.0}),
     r"no joint named 'panda_finger_joint9' to lock \(model_options.locked_joints\)"),
    (ModelOptions(base=BaseWeld(frame="no_such_link")),
     r"no frame named 'no_such_link' to weld"),
    (ModelOptions(base=BaseWeld(frame="panda_link3"), locked_joints=FINGERS),
     r"frame 'panda_link3' is on body 'panda_link3', which a joint already carries"),
])
def test_the_loader_refuses_naming_the_model_and_what_to_set(options, match):
    published_robots()
    with pytest.raises(ValueError, match=match):
        load_arm(PANDA, options=options)


def test_unlocked_fingers_are_two_more_joints_with_their_own_effort_limits():
    published_robots()
    facts = model_facts(PANDA)
    assert facts.num_joints == 9
    assert facts.joint_names[-2:] == ("panda_finger_joint1", "panda_finger_joint2")
    assert facts.effort_limit[-2:] == (100.0, 100.0)


def test_the_shipped_published_arm_scenarios_take_the_models_limits():
    published_robots()
    panda, ur5 = load_scenario("panda"), load_scenario("ur5")
    assert panda.num_joints == 7 and ur5.num_joints == 6
    assert panda.torque_limits_nm == PANDA_EFFORTS
    assert ur5.torque_limits_nm == [150.0] * 3 + [28.0] * 3
    # The arm starts at rest on its trajectory (the home pose), inside its limits.
    np.testing.assert_allclose(panda.initial_position_deg, panda.trajectory.home_deg)
    facts = panda.model_facts()
    assert np.all(np.radians(panda.initial_position_deg) <= facts.position_upper)


def test_a_trajectory_outside_the_joint_limits_is_refused_naming_joint_limit_and_time():
    published_robots()
    panda = load_scenario("panda")
    with pytest.raises(ValueError, match=re.escape(
            "scenario 'trajectory' leaves the model's joint limits: joint 'panda_joint4' at "
            "t = 0.000 s: its position 0 deg is above the upper limit -3.999 deg")):
        apply_overrides(panda, {"trajectory": {"home_deg": [0.0] * 7}})
    with pytest.raises(ValueError, match=r"joint 'panda_joint1' at t = \d\.\d{3} s: its speed "
                                         r"[\d.]+ deg/s exceeds the limit 124\.6 deg/s"):
        apply_overrides(panda, {"trajectory": {"frequency_rad_s": [5.0] + [1.0] * 6}})


def test_the_gravity_feedforward_is_drakes_gravity_of_the_controllers_model():
    """InertiaShaping with the feedforward outputs M(q) u - tau_g(q) (tau_g from Drake's
    CalcGravityGeneralizedForces): on the Panda through InverseDynamics, on a vertical
    two-link arm through the closed-form expressions."""
    published_robots()
    panda = load_arm(PANDA, options=ModelOptions(locked_joints=FINGERS))
    vertical = _vertical_two_link()
    for plant in (panda, vertical):
        n = plant.num_velocities()
        context = plant.CreateDefaultContext()
        for gravity in (False, True):
            shaping = InertiaShaping(plant, gravity_feedforward=gravity)
            shaping_context = shaping.CreateDefaultContext()
            rng = np.random.default_rng(n)
            for _ in range(4):
                q = rng.uniform(-1.0, 1.0, n)
                qdot, u = rng.uniform(-2.0, 2.0, n), rng.uniform(-5.0, 5.0, n)
                shaping.get_estimated_state_input_port().FixValue(shaping_context,
                                                                  np.r_[q, qdot])
                shaping.get_control_input_port().FixValue(shaping_context, u)
                plant.SetPositions(context, q)
                expected = plant.CalcMassMatrix(context) @ u
                if gravity:
                    expected -= plant.CalcGravityGeneralizedForces(context)
                np.testing.assert_allclose(
                    shaping.get_generalized_force_output_port().Eval(shaping_context),
                    expected, rtol=1e-10, atol=1e-10)
    assert np.any(np.abs(plant.CalcGravityGeneralizedForces(context)) > 1.0)  # real gravity


def _vertical_two_link():
    """A two-link arm in a vertical plane (joint axes along y), gravity along -z."""
    from pydrake.multibody.parsing import Parser

    plant = MultibodyPlant(0.0)
    links = "".join(
        f"<link name='l{i}'><inertial><origin xyz='0.2 0 0'/><mass value='{m}'/><inertia "
        f"ixx='0.01' iyy='0.02' izz='0.02' ixy='0' ixz='0' iyz='0'/></inertial></link>"
        f"<joint name='j{i}' type='continuous'><parent link='{'world' if i == 0 else 'l0'}'/>"
        f"<child link='l{i}'/><origin xyz='{0.4 * i} 0 0'/><axis xyz='0 1 0'/></joint>"
        f"<transmission type='SimpleTransmission' name='t{i}'><actuator name='a{i}'/>"
        f"<joint name='j{i}'/></transmission>" for i, m in enumerate((3.0, 1.5)))
    Parser(plant).AddModelsFromString(f"<robot name='v'><link name='world'/>{links}</robot>",
                                      "urdf")
    plant.Finalize()
    return plant


def test_the_proposed_gamma1_keeps_the_worst_case_torque_within_the_limits():
    """The shipped Panda gains (the design's proposal) over its trajectory's range, sampled
    densely and apart from the design's own points: |tau_i| <= sum_j |M_ij(q)| gamma1_j +
    |g_i(q)| <= the effort limit at every configuration."""
    published_robots()
    panda = load_scenario("panda")
    gamma1 = np.asarray(panda.controllers["saturated-rise"].gains.gamma1)
    limits = np.asarray(panda.torque_limits_nm)
    span = configuration_range(panda, draws=20000, seed=11)
    plant = panda.load_arm()
    context = plant.CreateDefaultContext()
    worst = np.zeros(7)
    for q in span.points:
        plant.SetPositions(context, q)
        torque = (np.abs(plant.CalcMassMatrix(context)) @ gamma1
                  + np.abs(plant.CalcGravityGeneralizedForces(context)))
        np.maximum(worst, torque, out=worst)
    assert np.all(worst <= limits), (worst, limits)
    assert np.all(worst >= 0.5 * limits * np.array([0, 1, 0, 0, 0, 0, 0]))  # budget used
    budget = torque_budget(panda, span.points)
    assert np.all(budget.bound(gamma1) >= worst - 1e-9)  # the bound bounds it


def test_the_adaptive_law_does_not_apply_to_a_published_arm(tmp_path, capsys):
    published_robots()
    code = run_cli(["simulate", "--scenario", "ur5", "--controller", "adaptive-bounded",
                    "--duration", "0.1", "--steady-from", "0.05", "--out",
                    str(tmp_path / "out")])
    assert code == 2
    message = capsys.readouterr().err.strip().splitlines()
    assert len(message) == 1 and "planar two-link arm's regressor" in message[0]
    assert not (tmp_path / "out").exists()


def test_the_panda_tracks_at_1khz_within_its_limits(tmp_path):
    """A short sampled run of the shipped scenario: states finite, |u_i| <= gamma1_i, |tau_i|
    within the URDF's effort limits, no joint limit crossed, errors of hundredths of a
    degree."""
    published_robots()
    from satrise_drake.runs.simulate import simulate

    panda = apply_overrides(load_scenario("panda"), {"control_period_s": 0.001})
    panda = panda.with_run_window(2.0, 1.0)
    run = simulate(panda)
    s = run.summary
    assert s.all_finite and s.limits_crossed == []
    assert np.all(np.array(s.max_abs_control)
                  <= np.array(panda.controllers["saturated-rise"].gains.gamma1))
    assert np.all(np.array(s.max_abs_torque_nm) <= np.array(PANDA_EFFORTS))
    assert max(s.rms_error_deg) < 0.1
    assert math.isfinite(run.arrays["tau"].sum())
