"""An arm of three joints (the notebook's, models/three-link-arm.yaml), whose scenario names
only the saturated RISE law: every command runs on it, with every joint in every table and
figure, and what does not apply is named."""

import json

import numpy as np
import pytest
from helpers import require, run_cli

from satrise_drake.assembly import load_scenario
from satrise_drake.outputs.study import read_table

pytestmark = pytest.mark.slow

SCENARIO = "three-link-arm"
QUICK = ["--duration", "1.0", "--steady-from", "0.5", "--quiet"]


def test_the_scenario_states_only_the_saturated_rise_law():
    scenario = load_scenario(SCENARIO)
    assert scenario.num_joints == 3 and list(scenario.controllers) == ["saturated-rise"]
    assert scenario.friction.coulomb_nm == [0.2] * 3 and scenario.friction.stribeck_nm == [0.0] * 3


def test_simulate_and_compare(tmp_path, capsys):
    out = tmp_path / "sim"
    assert run_cli(["simulate", "--scenario", SCENARIO, "--out", str(out), *QUICK]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["rms_error_deg"]) == 3 and summary["all_finite"]
    assert np.all(np.array(summary["max_abs_torque_nm"]) <= [20.0, 10.0, 5.0])
    assert np.load(out / "log.npz")["q"].shape[1] == 3
    out = tmp_path / "cmp"
    assert run_cli(["compare", "--scenario", SCENARIO, "--out", str(out), *QUICK]) == 0
    err = capsys.readouterr().err
    assert "left out adaptive-bounded: the adaptive law has the planar two-link arm's" in err
    data = json.loads((out / "comparison.json").read_text())
    assert list(data["controllers"]) == ["pid-antiwindup", "saturated-rise"]
    assert data["gains_from"] == {"pid-antiwindup": "fair rule", "saturated-rise": "scenario"}
    assert "adaptive-bounded" in data["left_out"]
    report = (out / "comparison.md").read_text()
    assert "RMS error joint2 [deg]" in report and "joint2: lowest" in report
    assert "are not shown" in report  # the paper's figures are for its two joints


def test_margins_robustness_and_a_sweep(tmp_path, capsys):
    require("control")
    out = tmp_path / "margins"
    assert run_cli(["margins", "--scenario", SCENARIO, "--points", "1", "--out", str(out),
                    "--quiet"]) == 0
    margins = json.loads((out / "margins.json").read_text())
    assert [row["channel"] for row in margins["summary"]] == ["joint0", "joint1", "joint2"]
    cases = tmp_path / "cases.yaml"
    cases.write_text("duration_s: 0.6\nsteady_state_from_s: 0.3\ncases:\n  - name: nominal\n"
                     "  - name: heavier\n    overrides: {controller_inertia_scale: 1.2}\n"
                     "  - name: two-joint-disturbance\n    overrides:\n"
                     "      disturbance: {step_amplitude_nm: [1.0, 0.5]}\n")
    out = tmp_path / "rob"
    assert run_cli(["robustness", "--cases", str(cases), "--scenario", SCENARIO, "--out",
                    str(out), "--quiet"]) == 0
    data = json.loads((out / "robustness.json").read_text())
    assert set(data["cases"]["nominal"]["controllers"]) == {"pid-antiwindup", "saturated-rise"}
    for summary in data["cases"]["heavier"]["controllers"].values():
        assert len(summary["rms_error_deg"]) == 3 and summary["all_finite"]
    refused = data["cases"]["two-joint-disturbance"]["refused"]
    assert set(refused) == {"pid-antiwindup", "saturated-rise"}
    assert "does not fit 'three-link-arm'" in refused["saturated-rise"]
    assert "| error joint2 |" in (out / "robustness.md").read_text()
    require("dask.distributed")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"base: {SCENARIO}\nduration_s: 0.6\nsteady_state_from_s: 0.3\n"
                     "samples: 2\nseed: 3\nparameters:\n"
                     "  - {path: 'initial_position_deg[2]', uniform: [0.0, 90.0]}\n")
    out = tmp_path / "sweep"
    assert run_cli(["sweep", "--config", str(sweep), "--out", str(out), "--workers", "1",
                    "--quiet"]) == 0, capsys.readouterr().err
    rows = read_table(next(out.glob("runs.*")))
    assert {r["controller"] for r in rows} == {"pid-antiwindup", "saturated-rise"}
    assert all(r["status"] == "ok" and np.isfinite(r["rms_error_deg[2]"]) for r in rows)
    assert "median per joint [deg]" in (out / "sweep.md").read_text()
