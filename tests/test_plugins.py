"""A fourth controller and a new sensor, each one file (tests/plugins/) and one registration
line, run through simulate, compare, robustness, margins, a sweep on Dask workers and the
reports, with no file of the package edited for them."""

import json

import numpy as np
import pytest
from helpers import require, run_cli
from plugins import computed_torque, position_delay
from plugins.position_delay import PositionDelayConfig

from satrise_drake.assembly import load_scenario
from satrise_drake.assembly.registry import (
    controller_names,
    register_controller,
    register_sensor,
    sensor_names,
    unregister_controller,
    unregister_sensor,
)
from satrise_drake.outputs.comparison import write_comparison
from satrise_drake.outputs.margins import write_margins
from satrise_drake.outputs.robustness import write_robustness
from satrise_drake.runs.compare import compare
from satrise_drake.runs.margins import scenario_margins
from satrise_drake.runs.robustness import load_cases, robustness
from satrise_drake.runs.simulate import simulate

pytestmark = pytest.mark.slow

NAME, SENSOR = computed_torque.NAME, position_delay.NAME


@pytest.fixture
def plugins():
    register_controller(computed_torque.SPEC)  # the controller's one registration line
    register_sensor(position_delay.SPEC)       # the sensor's
    yield
    unregister_controller(NAME)
    unregister_sensor(SENSOR)


def short(name="paper-experiment", duration=0.6, steady=0.3):
    scenario = load_scenario(name).with_run_window(duration, steady)
    scenario.initial_position_deg = [20.0, -10.0]
    return scenario


def test_they_simulate_from_a_scenario_file_and_the_command_line(plugins, tmp_path, capsys):
    assert controller_names()[-1] == NAME and SENSOR in sensor_names()
    path = tmp_path / "s.yaml"
    path.write_text("initial_position_deg: [20.0, -10.0]\ncontrol_period_s: 0.001\n"
                    "controllers:\n  computed-torque: {kp: [900.0, 900.0], kd: [60.0, 60.0]}\n"
                    "sensors:\n  position_delay: {}\n")
    scenario = load_scenario(str(path)).with_run_window(1.0, 0.5)
    assert isinstance(scenario.controllers[NAME], computed_torque.ComputedTorqueConfig)
    assert isinstance(scenario.sensors[SENSOR], PositionDelayConfig)
    run = simulate(scenario, NAME)
    assert run.summary.all_finite and run.summary.sign_switch_events is None
    assert max(run.summary.rms_error_deg) < 0.5  # it tracks, through the delay
    assert np.all(np.abs(run["tau"]) <= np.asarray(scenario.torque_limits_nm) + 1e-9)
    # The sensor is in the loop: the measured positions are the true ones one sample late.
    k = np.searchsorted(run.t, 0.7)
    np.testing.assert_allclose(run["q_measured"][k], run["q"][k - 1], atol=1e-12)
    out = tmp_path / "out"
    assert run_cli(["simulate", "--scenario", str(path), "--controller", NAME, "--duration",
                    "0.3", "--steady-from", "0.1", "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["controller"] == NAME
    capsys.readouterr()


def test_they_run_in_compare_and_robustness_and_their_reports(plugins, tmp_path):
    scenario = short()
    comparison = compare(scenario)
    assert list(comparison.runs) == ["pid-antiwindup", "adaptive-bounded", "saturated-rise", NAME]
    assert comparison.gains_from[NAME] == "fair rule"  # no block: critically damped
    files = write_comparison(comparison, str(tmp_path / "cmp"))
    assert "| computed-torque PD |" in (tmp_path / "cmp" / "comparison.md").read_text()
    document = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert NAME in document["controllers"] and files["comparison.json"].endswith(".json")

    cases = tmp_path / "cases.yaml"
    cases.write_text("base: paper-experiment-hardware\nduration_s: 0.6\nsteady_state_from_s: 0.3\n"
                     "cases:\n  - name: hardware\n  - name: delayed\n    overrides:\n"
                     "      sensors: {position_delay: {}}\n")
    results = robustness(load_cases(str(cases)))
    assert [list(r.runs) for r in results] == [controller_names()] * 2
    delayed = results[1].case.scenario
    assert list(delayed.sensors) == ["encoder", "position_noise", "velocity_estimate", SENSOR]
    write_robustness(results, str(tmp_path / "rob"))
    report = (tmp_path / "rob" / "robustness.md").read_text()
    assert "| delayed | computed-torque PD |" in report


def test_margins_linearise_both_and_show_the_delay(plugins, tmp_path):
    require("control")
    hardware = load_scenario("paper-experiment-hardware").with_run_window(12.0, 10.0)
    delayed = load_scenario("paper-experiment-hardware").with_run_window(12.0, 10.0)
    delayed.sensors[SENSOR] = PositionDelayConfig()
    plain = scenario_margins(hardware, NAME, points=1, counterpart=False)
    late = scenario_margins(delayed, NAME, points=1, counterpart=False)
    assert plain.stable == [True]
    for joint in range(2):
        m, m_late = plain.margins[0][joint], late.margins[0][joint]
        # One period of delay costs w T at the crossover (a few degrees at ~50 rad/s, 1 ms).
        cost = m.phase_margin_deg - m_late.phase_margin_deg
        expected = np.degrees(m_late.crossover_rad_s * hardware.control_period_s)
        assert 0.6 * expected < cost < 1.6 * expected, (joint, cost, expected)
    write_margins(late, str(tmp_path / "margins"))
    assert json.loads((tmp_path / "margins" / "margins.json").read_text())["controller"] == NAME


def test_a_sweep_runs_them_on_dask_workers(plugins, tmp_path, capsys):
    require("dask.distributed")
    base = tmp_path / "base.yaml"
    base.write_text("initial_position_deg: [20.0, -10.0]\ncontrol_period_s: 0.001\n"
                    "sensors:\n  position_delay: {}\n"
                    "controllers:\n  computed-torque: {kp: [900.0, 900.0], kd: [60.0, 60.0]}\n")
    config = tmp_path / "sweep.yaml"
    config.write_text(f"base: {base}\ncontrollers: [computed-torque]\nduration_s: 0.4\n"
                      "steady_state_from_s: 0.2\nsamples: 3\nseed: 1\nparameters:\n"
                      "  - {path: 'controllers.computed-torque.kp[0]', uniform: [600, 1200]}\n")
    out = tmp_path / "sweep"
    assert run_cli(["sweep", "--config", str(config), "--out", str(out), "--workers", "1",
                    "--quiet"]) == 0, capsys.readouterr().err
    from satrise_drake.outputs.study import read_table

    rows = read_table(next(out.glob("runs.*")))
    assert [r["status"] for r in rows] == ["ok"] * 3 and {r["controller"] for r in rows} == {NAME}
    assert len({r["controllers.computed-torque.kp[0]"] for r in rows}) == 3
    assert "computed-torque PD" in (out / "sweep.md").read_text()
