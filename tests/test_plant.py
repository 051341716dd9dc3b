"""The URDF arm against the authors' closed-form model, footnote 9's bound, and loading."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from satrise_drake.assembly import load_arm, two_link_parameters
from satrise_drake.assembly.arm import resolve_model_path

URDF = resolve_model_path("two_link_arm.urdf")


def urdf_parameters(path):
    """p1, p2, p3 straight from the URDF's numbers (no Drake involved)."""
    root = ET.parse(path).getroot()

    def inertial(link_name):
        link = root.find(f"link[@name='{link_name}']")
        node = link.find("inertial")
        mass = float(node.find("mass").get("value"))
        com = np.array([float(v) for v in node.find("origin").get("xyz").split()])
        izz = float(node.find("inertia").get("izz"))
        return mass, np.hypot(com[0], com[1]), izz

    joint2 = root.find("joint[@name='joint2']")
    l1 = float(joint2.find("origin").get("xyz").split()[0])
    (m1, lc1, i1), (m2, lc2, i2) = inertial("link1"), inertial("link2")
    p1 = m1 * lc1 ** 2 + i1 + m2 * (l1 ** 2 + lc2 ** 2) + i2
    p2 = m2 * lc2 ** 2 + i2
    p3 = m2 * l1 * lc2
    return p1, p2, p3


def test_mass_matrix_matches_closed_form():
    plant = load_arm(URDF)
    context = plant.CreateDefaultContext()
    p1, p2, p3 = urdf_parameters(URDF)
    assert (p1, p2, p3) == pytest.approx((1.05, 0.09, 0.01))
    for q in np.random.default_rng(0).uniform(-10, 10, size=(25, 2)):
        plant.SetPositions(context, q)
        c2 = np.cos(q[1])
        expected = np.array([[p1 + 2 * p3 * c2, p2 + p3 * c2], [p2 + p3 * c2, p2]])
        np.testing.assert_allclose(plant.CalcMassMatrix(context), expected, atol=1e-12)
    params = two_link_parameters(plant)
    assert (params.p1, params.p2, params.p3) == pytest.approx((p1, p2, p3))


def test_coriolis_matches_closed_form():
    plant = load_arm(URDF)
    context = plant.CreateDefaultContext()
    _, _, p3 = urdf_parameters(URDF)
    for q, v in np.random.default_rng(1).normal(size=(10, 2, 2)):
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        s2 = np.sin(q[1])
        vm = np.array([[-p3 * s2 * v[1], -p3 * s2 * (v[0] + v[1])], [p3 * s2 * v[0], 0.0]])
        np.testing.assert_allclose(plant.CalcBiasTerm(context), vm @ v, atol=1e-12)


def test_inertia_bound_of_footnote_9():
    plant = load_arm(URDF)
    context = plant.CreateDefaultContext()
    norms = []
    for q2 in np.linspace(-np.pi, np.pi, 721):
        plant.SetPositions(context, [0.0, q2])
        norms.append(np.linalg.norm(plant.CalcMassMatrix(context), 2))
    assert max(norms) <= 1.15
    assert max(norms) == pytest.approx(two_link_parameters(plant).max_mass_matrix_norm(), rel=1e-6)


def test_horizontal_plane_and_continuous_joints():
    plant = load_arm(URDF)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0.7, -1.3])
    np.testing.assert_allclose(plant.CalcGravityGeneralizedForces(context), 0.0, atol=1e-12)
    assert np.all(np.isinf(plant.GetPositionLowerLimits()))
    assert np.all(np.isinf(plant.GetPositionUpperLimits()))
    assert plant.num_actuators() == 2
    np.testing.assert_array_equal(plant.MakeActuationMatrix(), np.eye(2))


def test_bad_model_files(tmp_path):
    with pytest.raises(ValueError, match="model file not found"):
        load_arm(str(tmp_path / "missing.urdf"))
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ValueError, match="cannot load model"):
        load_arm(str(broken))
    unactuated = tmp_path / "free.urdf"
    unactuated.write_text(
        "<robot name='x'><link name='world'/><link name='a'><inertial><mass value='1'/>"
        "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/></inertial></link>"
        "<joint name='j' type='continuous'><parent link='world'/><child link='a'/>"
        "<axis xyz='0 0 1'/></joint></robot>")
    # A joint without a transmission gets an actuator (without a <limit effort>: unlimited).
    plant = load_arm(str(unactuated))
    assert plant.num_actuators() == 1
    assert plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).effort_limit() == np.inf
    ball = tmp_path / "ball.sdf"
    ball.write_text(
        "<sdf version='1.9'><model name='x'><link name='a'><inertial><mass>1</mass><inertia>"
        "<ixx>1</ixx><iyy>1</iyy><izz>1</izz></inertia></inertial></link><joint name='j' "
        "type='ball'><parent>world</parent><child>a</child></joint></model></sdf>")
    with pytest.raises(ValueError, match=r"joint 'j' is ball_rpy \(3 degrees of freedom\); only joints of "
                                         r"one degree of freedom are driven"):
        load_arm(str(ball))
