import json
import math
import os

import numpy as np
import pytest
from helpers import SUMMARY_KEYS, paper_gains, run_cli

from satrise_drake.cli import main
from satrise_drake.outputs.files import MARKER


def test_simulate_writes_every_file(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--duration", "0.6", "--steady-from", "0.3", "--out", str(out),
                 "--quiet"]) == 0
    assert sorted(os.listdir(out)) == [MARKER, "log.npz", "summary.json", "torque.png",
                                       "tracking_error.png"]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == SUMMARY_KEYS
    assert summary["duration_s"] == pytest.approx(0.6)
    assert summary["all_finite"] is True
    assert summary["controller"] == "saturated-rise" and summary["scenario"] == "paper-experiment"
    assert np.all(np.array(summary["max_abs_torque_nm"]) <= [60.0, 15.0])
    log = np.load(out / "log.npz")
    for name in ("t", "q", "q_desired", "e1", "tau", "u", "tanh_e_f", "tanh_v", "e2"):
        assert name in log.files
    # The logged trajectory is section VI's, (45 + 60 sin 2t)(1 - exp(-0.01 t^3)) deg.
    t = log["t"]
    q_d = np.radians((45 + 60 * np.sin(2 * t)) * (1 - np.exp(-0.01 * t ** 3)))
    np.testing.assert_allclose(log["q_desired"], np.column_stack([q_d, q_d]), atol=1e-12)
    assert np.all(np.abs(log["u"]) <= [52.0, 13.0])
    np.testing.assert_allclose(log["u"], [52.0, 13.0] * log["tanh_v"])
    assert json.loads(capsys.readouterr().out) == summary


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["pid-antiwindup", "adaptive-bounded"])
def test_simulate_accepts_every_controller(tmp_path, capsys, controller):
    out = tmp_path / controller
    assert main(["simulate", "--controller", controller, "--duration", "0.3", "--steady-from", "0.1", "--out", str(out),
                 "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == controller and summary["sign_switch_events"] is None
    capsys.readouterr()


@pytest.mark.parametrize("args, message", [
    (["--scenario", "nope"], "unknown scenario 'nope'"),
    (["--duration", "-1"], "must be positive"),
    (["--controller", "lqr"], "invalid choice"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "run"
    assert run_cli(["simulate", "--out", str(out), "--quiet", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err
    assert not out.exists()
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".run")]


def test_bad_scenario_file_names_the_field(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(paper_gains(gamma1=[52.0, 0.0]))
    assert main(["simulate", "--scenario", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "gain 'gamma1' must be positive" in err


def test_unwritable_output(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(["simulate", "--duration", "0.05", "--steady-from", "0.02", "--out",
                 str(blocker / "sub"), "--quiet"])
    assert code == 2
    assert "cannot write output folder" in capsys.readouterr().err


@pytest.mark.parametrize("value", [math.inf, -math.inf, 1e-3, 2, [1.0, math.inf], "plain",
                                   {"a": [1, 2]}, True, None])
def test_a_set_value_reaches_a_child_as_the_user_wrote_it(value):
    """`drive --with-robot` passes --set to its robot child as YAML text: `.inf` stays an
    infinity (as JSON text it was `Infinity`, a string to YAML, and refused)."""
    from satrise_drake.cli.common import override, yaml_text

    assert override(f"duration_s={yaml_text(value)}") == ("duration_s", value)
