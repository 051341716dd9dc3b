"""The planar two-link arm from (p1, p2, p3) or from its links, its URDF, and
``satrise-drake urdf``."""

import dataclasses
import json
import math

import numpy as np
import pytest
from helpers import run_cli

from satrise_drake import PlanarTwoLinkArm, load_scenario, planar_arm_urdf
from satrise_drake.assembly.arm import load_arm, two_link_parameters
from satrise_drake.assembly.planar_arm import FROM_P_DEFAULTS

RNG = np.random.default_rng(20140301)


def write_urdf(folder, arm, name="arm.urdf"):
    path = folder / name
    path.write_text(planar_arm_urdf(arm))
    return str(path)


def link_numbers(plant, name):
    """(mass, centre of mass along x, (Ixx, Iyy, Izz) about the centre of mass) of a body."""
    context = plant.CreateDefaultContext()
    spatial = plant.GetBodyByName(name).CalcSpatialInertiaInBodyFrame(context)
    com = spatial.get_com()
    about_com = spatial.get_unit_inertia().ShiftToCenterOfMass(com).get_moments()
    return spatial.get_mass(), com, spatial.get_mass() * about_com


def ps(parameters):
    return (parameters.p1, parameters.p2, parameters.p3)


def random_arm(with_moments: bool) -> PlanarTwoLinkArm:
    m1, m2 = RNG.uniform(0.5, 6.0, 2)
    l1, l2 = RNG.uniform(0.15, 1.0, 2)
    i1, i2 = RNG.uniform(0.005, 0.8, 2)
    moments = {}
    if with_moments:  # (Ixx, Iyy) with Ixx + Iyy >= Izz and |Ixx - Iyy| <= Izz
        for key, izz in (("I1_xx_yy", i1), ("I2_xx_yy", i2)):
            ixx = RNG.uniform(0.05, 0.5) * izz
            moments[key] = (ixx, izz - ixx + RNG.uniform(0.0, 2 * ixx))
    return PlanarTwoLinkArm(m1=m1, m2=m2, l1=l1, l2=l2, lc1=RNG.uniform(0, l1),
                            lc2=RNG.uniform(0, l2), I1=i1, I2=i2, **moments)


def test_the_default_convention_is_the_shipped_arm(tmp_path):
    arm = PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01)
    shipped = load_arm("two_link_arm.urdf")
    joint2 = shipped.GetJointByName("joint2").frame_on_parent().GetFixedPoseInBodyFrame()
    assert arm.l1 == pytest.approx(joint2.translation()[0], rel=1e-12)
    assert (arm.l1, arm.m1, arm.m2, arm.lc1) == tuple(FROM_P_DEFAULTS[k]
                                                      for k in ("l1", "m1", "m2", "lc1"))
    for link, mass, lc, izz in ((1, arm.m1, arm.lc1, arm.I1), (2, arm.m2, arm.lc2, arm.I2)):
        m, com, moments = link_numbers(shipped, f"link{link}")
        assert mass == pytest.approx(m, rel=1e-12)
        assert lc == pytest.approx(com[0], rel=1e-12)
        assert izz == pytest.approx(moments[2], rel=1e-12)
    assert (arm.lc2, arm.I1, arm.I2) == pytest.approx((0.01, 0.47, 0.08975), rel=1e-12)
    assert ps(two_link_parameters(shipped)) == pytest.approx(ps(arm), rel=1e-12)
    assert arm.max_mass_matrix_norm() == pytest.approx(1.0801, abs=1e-4)  # <= 1.15, footnote 9
    # With the shipped file's other two moments, every inertial number is the file's.
    whole = PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01, I1_xx_yy=(0.05, 0.45),
                                    I2_xx_yy=(0.01, 0.085))
    written = load_arm(write_urdf(tmp_path, whole))
    for name in ("link1", "link2"):
        for ours, theirs in zip(link_numbers(written, name), link_numbers(shipped, name)):
            np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-15)
    shipped_context, context = shipped.CreateDefaultContext(), written.CreateDefaultContext()
    for q in RNG.uniform(-np.pi, np.pi, (5, 2)):
        shipped.SetPositions(shipped_context, q)
        written.SetPositions(context, q)
        np.testing.assert_allclose(written.CalcMassMatrix(context),
                                   shipped.CalcMassMatrix(shipped_context), rtol=1e-12)


@pytest.mark.parametrize("k", range(6))
def test_drake_mass_matrix_is_the_closed_form_and_the_ps_round_trip(tmp_path, k):
    arm = random_arm(with_moments=bool(k % 2))
    plant = load_arm(write_urdf(tmp_path, arm))
    context = plant.CreateDefaultContext()
    for q in RNG.uniform(-2 * np.pi, 2 * np.pi, (8, 2)):
        plant.SetPositions(context, q)
        closed = arm.mass_matrix(q)
        np.testing.assert_allclose(plant.CalcMassMatrix(context), closed, rtol=1e-12,
                                   atol=1e-12 * np.abs(closed).max())
    np.testing.assert_allclose(ps(two_link_parameters(plant)), ps(arm), rtol=1e-12)
    again = PlanarTwoLinkArm.from_p(arm.p1, arm.p2, arm.p3, l1=arm.l1, l2=arm.l2, m1=arm.m1,
                                    m2=arm.m2, lc1=arm.lc1)
    np.testing.assert_allclose((again.lc2, again.I1, again.I2), (arm.lc2, arm.I1, arm.I2),
                               rtol=1e-9)
    np.testing.assert_allclose(ps(again), ps(arm), rtol=1e-12)
    if k % 2 == 0:  # the flat-link choice of the other two moments is inside the triangle
        for link in (1, 2):
            ixx, iyy, izz = arm.principal_moments(link)
            assert izz <= ixx + iyy and iyy <= ixx + izz and ixx <= iyy + izz


@pytest.mark.parametrize("make, message", [
    (lambda: PlanarTwoLinkArm.from_p(1.05, 0.01, 0.1),
     r"p2 = 0.01 kg m\^2 is not above m2 lc2\^2 = 0.025 .*a larger m2 or l1 gives a smaller lc2"),
    (lambda: PlanarTwoLinkArm.from_p(0.5, 0.09, 0.01),
     r"link 1's inertia I1 = p1 - p2 - m2 l1\^2 - m1 lc1\^2 would be -0.08"),
    (lambda: PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01, m2=-2.5), "'m2' must be positive"),
    (lambda: PlanarTwoLinkArm.from_p(1.05, 0.09, -0.01), "'p3' must be >= 0"),
    (lambda: PlanarTwoLinkArm.from_p(math.nan, 0.09, 0.01), "'p1' must be finite"),
    (lambda: PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01, l1=math.inf), "'l1' must be finite"),
    (lambda: PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01, I1_xx_yy=(0.01, 0.02)),
     r"link 1's principal moments .* break the triangle inequality \(Izz = 0.47 > Ixx \+ Iyy"),
    (lambda: PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01, I2_xx_yy=(0.2, 0.01)),
     r"link 2's .* triangle inequality \(Ixx = 0.2 > Iyy \+ Izz"),
    (lambda: PlanarTwoLinkArm(m1=-4, m2=2.5, l1=0.4, l2=0.35, lc1=0.15, lc2=0.01, I1=0.47,
                              I2=0.09), "'m1' must be positive"),
    (lambda: PlanarTwoLinkArm(m1=4, m2=2.5, l1=0.4, l2=0.35, lc1=-0.1, lc2=0.01, I1=0.47,
                              I2=0.09), "'lc1' must be >= 0"),
    (lambda: PlanarTwoLinkArm(m1=4, m2=2.5, l1=0.4, l2=0.35, lc1=0.15, lc2=0.01, I1=0.47,
                              I2=0.0), "'I2' must be positive"),
    (lambda: PlanarTwoLinkArm(m1=4, m2=2.5, l1=0.4, l2=math.nan, lc1=0.15, lc2=0.01, I1=0.47,
                              I2=0.09), "'l2' must be finite"),
    (lambda: PlanarTwoLinkArm(m1=4, m2="2.5", l1=0.4, l2=0.35, lc1=0.15, lc2=0.01, I1=0.47,
                              I2=0.09), "'m2' must be a number"),
    (lambda: PlanarTwoLinkArm(m1=4, m2=2.5, l1=0.4, l2=0.35, lc1=0.15, lc2=0.01, I1=0.47,
                              I2=0.09, I2_xx_yy=(0.05,)), "'I2_xx_yy' must be two numbers"),
])
def test_refusals_name_the_problem_in_one_line(make, message):
    with pytest.raises(ValueError, match=message) as error:
        make()
    assert "\n" not in str(error.value)


def test_drake_refuses_what_the_triangle_check_refuses(tmp_path):
    arm = PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01)
    object.__setattr__(arm, "I1_xx_yy", (0.01, 0.02))  # past the check, as a hand-written file
    with pytest.raises(ValueError, match="cannot load model"):
        load_arm(write_urdf(tmp_path, arm))


def test_urdf_is_the_shipped_form():
    text = planar_arm_urdf(PlanarTwoLinkArm.from_p(1.2, 0.1, 0.012), name="my_arm")
    head = text[: text.index("-->")]
    assert "p1 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2) + I2 = 1.2 kg m^2" in head
    assert "= 0.1 kg m^2" in head and "= 0.012 kg m^2" in head and "max_q ||M(q)||" in head
    assert '<robot name="my_arm">' in text
    for piece in ('<joint name="joint1" type="continuous">', '<joint name="joint2" type="continuous">',
                  '<actuator name="joint1_motor"/>', '<actuator name="joint2_motor"/>',
                  '<axis xyz="0 0 1"/>', "<box size=", "<cylinder radius="):
        assert piece in text, piece
    with pytest.raises(ValueError, match="robot's name"):
        planar_arm_urdf(PlanarTwoLinkArm.from_p(1.2, 0.1, 0.012), name="a <b>")


def test_cli_writes_an_arm_that_simulates(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    code = run_cli(["urdf", "--p", "1.2", "0.1", "0.012", "--m2", "3", "--out", str(urdf)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert out.splitlines()[0] == "p1 = 1.2 kg m^2, p2 = 0.1 kg m^2, p3 = 0.012 kg m^2"
    arm = PlanarTwoLinkArm.from_p(1.2, 0.1, 0.012, m2=3.0)
    assert f"max_q ||M(q)|| = {arm.max_mass_matrix_norm():.6g} kg m^2" in out
    assert ps(two_link_parameters(load_arm(str(urdf)))) == pytest.approx(ps(arm), rel=1e-12)
    # A scenario's relative model path is looked up beside the scenario file first; the
    # arm has no effort limits unless --effort-limits gives them, so the scenario states its.
    scenario = tmp_path / "my-arm.yaml"
    scenario.write_text("name: my-arm\nmodel: arm.urdf\nsteady_state_from_s: 0.1\n")
    with pytest.raises(ValueError, match=r"gives joint 'joint1' no effort limit"):
        load_scenario(str(scenario))
    scenario.write_text("name: my-arm\nmodel: arm.urdf\nsteady_state_from_s: 0.1\n"
                        "torque_limits_nm: [60, 15]\n")
    assert load_scenario(str(scenario)).model == str(urdf)
    # Gains are the arm's: simulate refuses the scenario without, pointing to design.
    run = tmp_path / "run"
    assert run_cli(["simulate", "--scenario", str(scenario), "--duration", "0.2",
                    "--out", str(run), "--quiet"]) == 2
    assert "`satrise-drake design --scenario my-arm" in capsys.readouterr().err
    assert not run.exists()
    assert run_cli(["design", "--scenario", str(scenario), "--margin-points", "0",
                    "--out", str(tmp_path / "design"), "--quiet"]) == 0
    code = run_cli(["simulate", "--scenario", str(scenario), "--duration", "0.2",
                    "--gains", str(tmp_path / "design" / "gains.yaml"),
                    "--out", str(run), "--quiet"])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((run / "summary.json").read_text())
    assert summary["all_finite"] is True and summary["scenario"] == "my-arm"


def test_cli_by_links_matches_from_p(tmp_path, capsys):
    urdf = tmp_path / "links.urdf"
    code = run_cli(["urdf", "--masses", "4", "2.5", "--lengths", "0.4", "0.35", "--com", "0.15",
                    "0.01", "--inertias", "0.47", "0.08975", "--moments1", "0.05", "0.45",
                    "--out", str(urdf)])
    assert code == 0, capsys.readouterr().err
    assert capsys.readouterr().out.startswith("p1 = 1.05 kg m^2, p2 = 0.09 kg m^2, p3 = 0.01")
    _, _, moments = link_numbers(load_arm(str(urdf)), "link1")
    np.testing.assert_allclose(moments, (0.05, 0.45, 0.47), rtol=1e-12)


@pytest.mark.parametrize("args, message", [
    (["--p", "1.05", "0.01", "0.1"], "p2 = 0.01 kg m^2 is not above m2 lc2^2"),
    (["--p", "1.05", "0.09", "0.01", "--m1", "-4"], "'m1' must be positive"),
    (["--p", "1.05", "0.09", "nan"], "'p3' must be finite"),
    (["--p", "1.05", "0.09", "0.01", "--moments2", "0.001", "0.002"], "triangle inequality"),
    (["--p", "1.05", "0.09", "0.01", "--masses", "4", "2.5"], "--masses describes the links"),
    (["--masses", "4", "2.5", "--lengths", "0.4", "0.35"], "the links need --com, --inertias"),
    (["--masses", "4", "2.5", "--lengths", "0.4", "0.35", "--com", "0.15", "0.01",
      "--inertias", "0.47", "0.09", "--m1", "3"], "--m1 goes with --p"),
    ([], "give --p P1 P2 P3, or the links"),
    (["--p", "1.05", "0.09"], "expected 3 arguments"),
])
def test_cli_bad_values_are_one_line_and_write_nothing(tmp_path, capsys, args, message):
    urdf = tmp_path / "arm.urdf"
    code = run_cli(["urdf", *args, "--out", str(urdf)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and message in err, err
    assert not urdf.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("out, message", [("arm.xml", "must end in .urdf"),
                                          ("", "must be a path"), (".", "is a folder")])
def test_cli_checks_the_out_path_first(tmp_path, capsys, monkeypatch, out, message):
    monkeypatch.chdir(tmp_path)
    # The arm is refused too; the path is named first, before any work.
    code = run_cli(["urdf", "--p", "1.05", "0.01", "0.1", "--out", out])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert list(tmp_path.iterdir()) == []


def test_the_arm_is_frozen():
    arm = PlanarTwoLinkArm.from_p(1.05, 0.09, 0.01)
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.m1 = 5.0


def test_effort_limits_written_are_the_plants_and_a_scenarios_default(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    assert run_cli(["urdf", "--p", "1.2", "0.1", "0.012", "--effort-limits", "250", "40",
                    "--out", str(urdf)]) == 0
    plant = load_arm(str(urdf))
    limits = [plant.get_joint_actuator(index).effort_limit()
              for index in plant.GetJointActuatorIndices()]
    assert limits == [250.0, 40.0]
    scenario = tmp_path / "my-arm.yaml"
    scenario.write_text("name: my-arm\nmodel: arm.urdf\n")
    assert load_scenario(str(scenario)).torque_limits_nm == [250.0, 40.0]
