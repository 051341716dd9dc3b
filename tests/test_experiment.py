"""Closed-loop runs of the paper's experiment (section VI)."""

import numpy as np
import pytest

from satrise_drake.assembly import load_scenario
from satrise_drake.runs import simulate
from satrise_drake.systems import StateProjection

PAPER_RMS_TORQUE = np.array([14.3363, 1.1883])


def test_literal_law_escapes_in_milliseconds_and_the_projection_does_not():
    scenario = load_scenario()
    scenario.controllers["saturated-rise"].projection = StateProjection(coordinates="raw")  # literal (8), (12)
    literal = simulate(scenario, duration_s=0.05, chunk_s=0.005)
    assert not literal.summary.all_finite
    assert literal.failure and "t = 0.00" in literal.failure  # within the first 10 ms
    assert literal.summary.duration_s < 0.01

    for projection in (StateProjection("tanh"), StateProjection("raw", e_f_bound=2.0, v_bound=3.0)):
        scenario.controllers["saturated-rise"].projection = projection
        run = simulate(scenario, duration_s=0.05, chunk_s=0.005)
        assert run.summary.all_finite and run.failure is None
        assert np.all(np.abs(run["u"]) <= [52.0, 13.0])
        assert np.all(np.abs(run["tanh_e_f"]) <= 1.0) and np.all(np.abs(run["tanh_v"]) <= 1.0)
        # Tanh(e_f) reaches its bound within ~3 ms, where the literal e_f is infinite.
        bound = np.tanh(projection.e_f_bound)
        assert np.abs(run["tanh_e_f"][-1, 0]) == pytest.approx(bound, rel=1e-6)


@pytest.fixture(scope="module")
def paper_run():
    # 14 s: the arm converges by ~6 s; the steady state is measured over t >= 10 s.
    return simulate(load_scenario(), duration_s=14.0)


@pytest.mark.slow
def test_paper_experiment_reaches_steady_state(paper_run):
    s = paper_run.summary
    assert s.all_finite
    assert np.all(np.array(s.max_abs_torque_nm) <= [60.0, 15.0])
    # Steady-state RMS over 10..14 s: 0.00110 / 0.00068 deg (docs/results/paper/summary.json:
    # 0.0010 / 0.00075 over 10..30 s); a regression that doubled the error, or lost the switching, fails here.
    np.testing.assert_allclose(s.rms_error_deg, [0.00110, 0.00068], rtol=0.25)
    assert np.all(np.array(s.final_abs_error_deg) < 0.005), s.final_abs_error_deg
    np.testing.assert_allclose(s.rms_torque_nm, PAPER_RMS_TORQUE, rtol=0.15)
    assert all(count > 10 for count in s.sign_switch_events)
    # It really started a full turn away, and the control stayed inside gamma1.
    np.testing.assert_allclose(np.degrees(paper_run["e1"][0]), [-360.0, 180.0], atol=1e-9)
    assert np.all(np.abs(paper_run["u"]) <= [52.0, 13.0])


@pytest.mark.slow
def test_plain_sign_form_agrees_with_the_witness_form():
    scenario = load_scenario()
    witness = simulate(scenario, duration_s=1.5)
    scenario.controllers["saturated-rise"].sign_mode = "plain"
    plain = simulate(scenario, duration_s=1.5)
    assert plain.summary.all_finite
    assert plain.summary.sign_switch_events[0] > 0
    assert np.degrees(np.max(np.abs(plain["q"] - witness["q"]))) < 0.05
    # The plain form makes the error-controlled integrator reject steps at each crossing.
    assert plain.stats["step_size_rejections"] > 10 * witness.stats["step_size_rejections"]
