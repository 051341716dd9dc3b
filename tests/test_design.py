"""The gain design: gamma1 from the torque budget, the linear loop's phase margin from the
closed form, beta from the bounds (18), the gains file, and the shipped arms' gains."""

import math

import numpy as np
import pytest
from helpers import published_robots, require, run_cli

from satrise_drake.assembly.scenario import apply_overrides, load_gains_file, load_scenario
from satrise_drake.runs.design import DesignSettings, design
from satrise_drake.systems.gain_design import design_joint, return_ratio
from satrise_drake.systems.gains import SaturatedRiseGains


@pytest.mark.parametrize("gamma1, margin", [(52.0, 25.0), (13.0, 20.0), (7.0, 25.0)])
def test_a_joints_loop_has_the_phase_margin_asked_at_its_crossover(gamma1, margin):
    """|L(j w_c)| = 1 and 180 + angle L(j w_c) = the margin, checked with python-control on
    L built from the gains (the characteristic polynomial of ``linearized_error_poles``)."""
    control = require("control")
    joint = design_joint(gamma1, phase_margin_deg=margin)
    k = joint.alpha2 + joint.alpha3 + joint.gamma2 - joint.alpha1
    loop = control.tf(
        gamma1 * k * np.array([1.0, joint.alpha1 + joint.gamma2, joint.alpha1 * joint.gamma2 + 1]),
        [1.0, gamma1 + joint.gamma2, 0.0, 0.0, 0.0])
    _, pm, _, wc = control.margin(loop)
    assert wc == pytest.approx(joint.crossover_rad_s, rel=1e-3)
    assert pm == pytest.approx(joint.phase_margin_deg, abs=0.05)
    assert joint.phase_margin_deg >= margin - 0.3
    value = return_ratio(1j * joint.crossover_rad_s, joint.alpha1, joint.alpha2, joint.alpha3,
                         gamma1, joint.gamma2)
    assert abs(value) == pytest.approx(1.0, rel=1e-9)
    # (24)'s conditions on alpha3 and gamma2 share the zeta the design found.
    assert joint.gamma2 > 1 / joint.zeta ** 2
    assert joint.alpha3 > 0.5 + gamma1 ** 2 * joint.zeta ** 2 / 4


def test_a_bandwidth_cap_lowers_gamma1_rather_than_break_24():
    free = design_joint(400.0, phase_margin_deg=25.0)
    capped = design_joint(400.0, phase_margin_deg=25.0, max_crossover_rad_s=100.0)
    assert free.crossover_rad_s > 400
    assert capped.crossover_rad_s <= 100.0 and capped.gamma1 < 400.0
    assert capped.zeta is not None and capped.phase_margin_deg >= 24.7


def test_the_design_for_the_paper_arm_keeps_the_torque_and_meets_24():
    scenario = load_scenario("paper-experiment")
    result = design(scenario, DesignSettings(margin_points=0))
    limits = np.array([60.0, 15.0])
    assert np.all(result.torque_bound_nm <= 0.95 * limits + 1e-9)
    assert np.max(result.torque_bound_nm / limits) == pytest.approx(0.95, abs=0.01)
    # The bound by hand: max_q |M_ij| over q2 (the arm is planar: M depends on q2 alone).
    plant = scenario.load_arm()
    context = plant.CreateDefaultContext()
    mass = np.zeros((2, 2))
    for q2 in np.linspace(-np.pi, np.pi, 721):
        plant.SetPositions(context, [0.0, q2])
        mass = np.maximum(mass, np.abs(plant.CalcMassMatrix(context)))
    np.testing.assert_allclose(result.torque_bound_nm, mass @ result.gains.gamma1, rtol=1e-3)
    assert result.conditions is not None and result.conditions.all_hold
    assert all(abs(j.phase_margin_deg - 25.0) < 0.5 for j in result.joints)
    assert {row["gains"] for row in result.paper} == {"paper (section VI)", "proposed"}
    # The PID's fair rule follows the proposal; the adaptive law has none (its block stays).
    assert set(result.fair) == {"pid-antiwindup"}
    assert any("rho" in line for line in result.unmet)  # never claimed


def test_a_design_run_writes_a_gains_file_that_simulate_takes(tmp_path, capsys):
    out = tmp_path / "design"
    assert run_cli(["design", "--scenario", "paper-experiment", "--margin-points", "0",
                    "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} >= {"gains.yaml", "design.md", "design.json"}
    overrides = load_gains_file(str(out / "gains.yaml"))
    scenario = apply_overrides(load_scenario("paper-experiment"), overrides)
    gains = scenario.controllers["saturated-rise"].gains
    assert isinstance(gains, SaturatedRiseGains) and len(gains.gamma1) == 2
    assert "pid-antiwindup" in scenario.controllers
    assert run_cli(["simulate", "--gains", str(out / "gains.yaml"), "--duration", "0.2",
                    "--steady-from", "0.1", "--out", str(tmp_path / "run"), "--quiet"]) == 0
    capsys.readouterr()
    assert run_cli(["design", "--torque-reserve", "1.5", "--out", str(tmp_path / "x")]) == 2
    assert "torque reserve must be within [0, 1)" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_the_shipped_published_arms_gains_are_the_designs(name):
    """The gains in models/panda.yaml and models/ur5.yaml are what `design` proposes."""
    published_robots()
    scenario = load_scenario(name)
    shipped = scenario.controllers["saturated-rise"].gains
    blank = apply_overrides(scenario, {"controllers": {"saturated-rise": None}})
    proposed = design(blank, DesignSettings(margin_points=0)).gains
    for field in ("alpha1", "alpha2", "alpha3", "gamma1", "gamma2", "beta"):
        np.testing.assert_allclose(getattr(proposed, field), getattr(shipped, field),
                                   rtol=2e-3, err_msg=field)
    assert all(math.isfinite(v) for v in proposed.beta)


def test_the_torque_budget_is_the_largest_inertia_over_the_trajectory_not_its_start(tmp_path):
    """On the paper's arm started at q2 = 90 deg (where |M_12| is its least) with a
    trajectory through q2 = 0: the budget is the maximum over the path, above the start's."""
    from satrise_drake.assembly.torque_budget import configuration_range, torque_budget

    scenario = apply_overrides(load_scenario("paper-experiment"), {
        "initial_position_deg": [0.0, 90.0], "trajectory": {
            "home_deg": [0.0, 90.0], "offset_deg": [0.0, 0.0], "amplitude_deg": [10.0, 90.0],
            "frequency_rad_s": [1.0, 1.0], "ramp_per_s3": [1.0, 1.0]}})
    span = configuration_range(scenario)
    budget = torque_budget(scenario, span.points)
    plant = scenario.load_arm(controller=True)
    context = plant.CreateDefaultContext()
    masses = []
    for q in span.points:
        plant.SetPositions(context, q)
        masses.append(np.abs(plant.CalcMassMatrix(context)))
    np.testing.assert_allclose(budget.mass_abs_max, np.max(masses, axis=0), rtol=1e-12)
    assert np.any(budget.mass_abs_max > masses[0] * (1 + 1e-3))  # the start is not the worst


def test_beta_is_24s_least_value_over_gamma1_times_the_factor():
    """beta gamma1 > zeta_Nd1 + zeta_Nd2 / alpha3 (24), with BETA_FACTOR over it: beta is that
    sum divided by gamma1 (to the gains' four significant digits)."""
    from satrise_drake.runs.design import BETA_FACTOR

    result = design(load_scenario("paper-experiment"), DesignSettings(margin_points=0))
    g = result.gains
    need = result.nd.zeta_nd1 + result.nd.zeta_nd2 / np.asarray(g.alpha3)
    np.testing.assert_allclose(np.asarray(g.beta) * np.asarray(g.gamma1), BETA_FACTOR * need,
                               rtol=2e-3)


def test_a_sampled_loops_delay_comes_off_each_joints_phase_margin(tmp_path):
    """Designed for a 1 kHz loop, each joint's linear loop (its viscous pole included) with
    1.5 periods of delay, L(j w) exp(-j w 1.5 T), has the margin the design reports
    (python-control on its frequency response), and the design names a joint below the margin
    asked; the same loop without the delay has more."""
    control = require("control")
    scenario = apply_overrides(load_scenario("paper-experiment"), {"control_period_s": 0.001})
    result = design(scenario, DesignSettings(margin_points=0))
    omega = np.geomspace(0.1, 3000.0, 20000)
    for joint in result.joints:
        values = return_ratio(1j * omega, joint.alpha1, joint.alpha2, joint.alpha3,
                              joint.gamma1, joint.gamma2, joint.damping_rad_s)
        delayed = control.frd(values * np.exp(-1j * omega * 1.5e-3), omega)
        _, pm, _, _, wc, _ = control.stability_margins(delayed, returnall=False, method="frd")
        assert pm == pytest.approx(joint.phase_margin_deg, abs=0.3)
        assert wc == pytest.approx(joint.crossover_rad_s, rel=1e-2)
        if joint.phase_margin_deg < 25.0 - 0.5:
            assert any(f"phase margin is {joint.phase_margin_deg:.3g} deg" in line
                       for line in result.unmet)
        undelayed = control.frd(values, omega)
        assert control.stability_margins(undelayed, method="frd")[1] > pm + 1.0
