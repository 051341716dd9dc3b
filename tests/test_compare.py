import json
import os

import numpy as np
import pytest
from helpers import SUMMARY_KEYS

from satrise_drake.assembly import load_scenario
from satrise_drake.cli import main
from satrise_drake.outputs.comparison import comparison_markdown
from satrise_drake.outputs.files import MARKER
from satrise_drake.runs.compare import Comparison
from satrise_drake.runs.run import Run, Summary


@pytest.mark.slow
def test_short_compare_run(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--duration", "1.0", "--steady-from", "0.5", "--out", str(out),
                 "--quiet"]) == 0
    assert sorted(os.listdir(out)) == [MARKER, "comparison.json", "comparison.md",
                                       "fig1_tracking_errors.png", "fig2_torques.png"]
    data = json.loads((out / "comparison.json").read_text())
    assert list(data["controllers"]) == ["pid-antiwindup", "adaptive-bounded", "saturated-rise"]
    for name, summary in data["controllers"].items():
        assert set(summary) == SUMMARY_KEYS
        assert summary["controller"] == name and summary["all_finite"]
        assert np.all(np.array(summary["max_abs_torque_nm"]) <= [60.0, 15.0])
        assert all(e > 0 for e in summary["rms_error_deg"])  # a steady state inside the run
    assert "## Rankings" in (out / "comparison.md").read_text()
    # A run that ends before its steady state is refused up front.
    assert main(["compare", "--duration", "1.0", "--out", str(out), "--quiet"]) == 2
    assert "not within the 1 s runs" in capsys.readouterr().err


def fake_run(name, errors):
    n = len(errors)
    summary = Summary(controller=name, scenario="s", duration_s=30.0, steady_state_from_s=10.0,
                      rms_error_deg=errors, rms_torque_nm=[14.0, 1.2, 0.5][:n],
                      max_abs_torque_nm=[60.0, 15.0, 5.0][:n], final_abs_error_deg=[0.1] * n,
                      sign_switch_events=None, wall_time_s=1.0, real_time_factor=30.0,
                      all_finite=True)
    return Run(summary=summary, t=np.zeros(1), arrays={})


def comparison(runs, scenario="paper-experiment", **kwargs):
    return Comparison(load_scenario(scenario), runs, **kwargs)


def test_report_states_the_rankings_and_the_paper_figures():
    runs = {"pid-antiwindup": fake_run("pid-antiwindup", [8.0, 1.0]),
            "adaptive-bounded": fake_run("adaptive-bounded", [4.0, 2.0]),
            "saturated-rise": fake_run("saturated-rise", [0.1, 0.2])}
    text = comparison_markdown(comparison(runs))
    assert "(8.3857)" in text and "(0.1607)" in text and "(14.336)" in text
    # The paper's hardware orders: joint 1 RISE < adaptive < PID, joint 2 RISE < PID < adaptive.
    assert text.count("**holds** here") == 2 and "does not hold" not in text
    runs["adaptive-bounded"] = fake_run("adaptive-bounded", [9.0, 1.5])  # joint 1 reordered
    text = comparison_markdown(comparison(runs))
    assert text.count("**holds** here") == 1
    assert ("joint 1, the paper's hardware order (saturated RISE < adaptive bounded-torque < "
            "PID with anti-windup): **does not hold** here (saturated RISE < PID") in text
    runs["adaptive-bounded"] = fake_run("adaptive-bounded", [9.0, 0.5])
    runs["saturated-rise"] = fake_run("saturated-rise", [0.1, 0.7])
    text = comparison_markdown(comparison(runs))
    assert text.count("**does not hold** here") == 2
    assert "- joint 2: lowest steady-state RMS error: **adaptive bounded-torque**" in text


def test_report_of_another_arm_has_a_column_per_joint_and_no_paper_figures():
    runs = {"pid-antiwindup": fake_run("pid-antiwindup", [8.0, 1.0, 3.0]),
            "saturated-rise": fake_run("saturated-rise", [0.1, 0.2, 0.3])}
    text = comparison_markdown(comparison(
        runs, "three-link-arm", left_out={"adaptive-bounded": "the planar regressor"},
        gains_from={"pid-antiwindup": "fair rule", "saturated-rise": "scenario"}))
    header = next(line for line in text.splitlines() if line.startswith("| controller"))
    assert "RMS error joint 3 [deg]" in header and "RMS torque joint 3 [N m]" in header
    assert "(8.3857)" not in text and "are not shown" in text
    assert "| PID with anti-windup | 8 | 1 | 3 |" in text  # significant figures
    assert "fair rule" in text and "- adaptive bounded-torque: the planar regressor" in text
    assert "- joint 3: lowest steady-state RMS error: **saturated RISE**" in text
    assert "paper's hardware order" not in text


def test_report_without_a_steady_state_has_no_ranking():
    runs = {"pid-antiwindup": fake_run("pid-antiwindup", [float("nan")] * 2),
            "saturated-rise": fake_run("saturated-rise", [0.001, 0.002])}
    assert "No ranking" in comparison_markdown(comparison(runs))
