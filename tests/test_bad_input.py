"""Every bad input is one line, a nonzero exit, and no output left behind."""

import json
import os

import pytest
from helpers import paper_gains, run_cli

BAD_SCENARIOS = {
    "unknown field": ("gainz: 1\n", "unknown scenario field 'gainz'"),
    "mistyped field": ("torque_limits_nm: [60, fifteen]\n", "'torque_limits_nm' must be a list of numbers"),
    "gain size": (paper_gains(alpha1=[1, 2, 3]), "gain 'alpha1' must have 2 entries"),
    "gains missing": ("controllers:\n  saturated-rise:\n    gains:\n      alpha1: [1, 2]\n",
                      "gains 'alpha2', 'alpha3', 'gamma1', 'gamma2', 'beta' are not given"),
    "gain sign": (paper_gains(gamma2=[22, -19]), "gain 'gamma2' must be positive"),
    "non-finite initial condition": ("initial_velocity_deg_s: [.inf, 0]\n", "'initial_velocity_deg_s'"),
    "missing URDF": ("model: nowhere.urdf\n", "model file not found: 'nowhere.urdf'"),
    "negative duration": ("duration_s: -3\n", "'duration_s' must be positive"),
    "negative period": ("control_period_s: -0.001\n", "'control_period_s' must be >= 0"),
    "PID gain sign": ("controllers:\n  pid-antiwindup:\n    kd: [-1, 1]\n",
                      "PID gain 'kd' must be >= 0"),
    "adaptive bound": ("controllers:\n  adaptive-bounded:\n    kp: [100, 1]\n",
                       "a-priori torque bound"),
    "not YAML": ("duration_s: [1,\n", "not valid YAML"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_bad_scenario_file(tmp_path, capsys, case):
    text, message = BAD_SCENARIOS[case]
    path = tmp_path / "s.yaml"
    path.write_text(text)
    controller = "adaptive-bounded" if case == "adaptive bound" else "pid-antiwindup"
    out = tmp_path / "out"
    code = run_cli(["simulate", "--scenario", str(path), "--controller", controller,
                    "--duration", "0.1", "--steady-from", "0.05", "--out", str(out),
                    "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()
    assert os.listdir(tmp_path) == ["s.yaml"]  # no staging folder left behind


def test_malformed_urdf(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("<robot name='x'><link name='a'>")
    path = tmp_path / "s.yaml"
    path.write_text(f"model: {urdf}\n")
    assert run_cli(["simulate", "--scenario", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "cannot load model" in err and err.count("\n") == 1


@pytest.mark.parametrize("args, message", [
    (["compare", "--scenario", "nope", "--out", "X"], "unknown scenario 'nope'"),
    (["compare", "--beside", "nope", "--duration", "0.1", "--out", "X"], "unknown scenario 'nope'"),
    (["simulate", "--controller", "mpc", "--out", "X"], "invalid choice: 'mpc'"),
    (["simulate", "--fps", "0", "--html", "a.html", "--out", "X"], "must be positive"),
    (["robustness", "--cases", "none.yaml", "--out", "X"], "robustness case file not found"),
    (["screenshot", "none.html", "--out", "x.png"], "no such HTML file"),
])
def test_bad_options(tmp_path, capsys, args, message):
    args = [str(tmp_path / a) if a in ("X", "a.html", "none.yaml", "none.html", "x.png") else a
            for a in args]
    assert run_cli([*args, *(["--quiet"] if args[0] != "screenshot" else [])]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "X").exists()


def test_a_diverging_run_says_when_and_what(tmp_path, capsys):
    path = tmp_path / "literal.yaml"
    path.write_text("initial_position_deg: [360.0, -180.0]\n"
                    + paper_gains() + "    projection:\n      coordinates: raw\n")
    out = tmp_path / "out"
    assert run_cli(["simulate", "--scenario", str(path), "--duration", "0.05", "--steady-from", "0.02", "--out", str(out),
                    "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "integration failed at t = 0.00" in err and "NaN" in err and err.count("\n") == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_finite"] is False
