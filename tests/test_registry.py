"""A controller is one registration: a fourth one, written here, runs through simulate,
compare, robustness and the reports without a package file edited for it."""

import json

import numpy as np
import pytest
from pydrake.systems.framework import BasicVector, LeafSystem

from satrise_drake import ControllerSpec, compare, register_controller, simulate
from satrise_drake.assembly import controller_names, load_scenario, unregister_controller
from satrise_drake.assembly.registry import controller_label, gain_space
from satrise_drake.outputs.comparison import write_comparison
from satrise_drake.outputs.robustness import write_robustness
from satrise_drake.runs.robustness import load_cases, robustness

pytestmark = pytest.mark.slow

NAME = "computed-torque-pd"


class ComputedTorquePd(LeafSystem):
    """``u = q_d'' + kp e1 + kd e1'``: an acceleration, so the loop applies ``tau = M u``."""

    def __init__(self, n: int, kp: float, kd: float):
        LeafSystem.__init__(self)
        self._n, self._kp, self._kd = n, kp, kd
        self._x = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._xd = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._qdd = self.DeclareVectorInputPort("desired_acceleration", n)
        self.DeclareVectorOutputPort("control", n, self._CalcControl)

    def _CalcControl(self, context, output: BasicVector) -> None:
        n, x, xd = self._n, self._x.Eval(context), self._xd.Eval(context)
        e1, e1dot = xd[:n] - x[:n], xd[n:] - x[n:]
        output.SetFromVector(self._qdd.Eval(context) + self._kp * e1 + self._kd * e1dot)


@pytest.fixture
def fourth_controller():
    spec = register_controller(ControllerSpec(
        name=NAME, label="computed-torque PD", control_is_acceleration=True, order=40,
        make=lambda scenario: ComputedTorquePd(len(scenario.initial_position_deg), 400.0, 40.0)))
    yield spec
    unregister_controller(NAME)


def test_a_controller_that_does_not_convert_is_refused_by_margins(fourth_controller, tmp_path,
                                                                  capsys):
    """A plain LeafSystem simulates, but it has no AutoDiffXd form: one line, before the run."""
    from helpers import require, run_cli

    require("control")
    out = tmp_path / "margins"
    assert run_cli(["margins", "--controller", NAME, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "cannot be linearised" in err and "ComputedTorquePd" in err and err.count("\n") == 1
    assert not out.exists()


def test_a_fourth_controller_runs_everywhere(fourth_controller, tmp_path):
    assert controller_names()[-1] == NAME and controller_label(NAME) == "computed-torque PD"
    scenario = load_scenario()
    scenario.initial_position_deg = [20.0, -10.0]
    scenario.duration_s, scenario.steady_state_from_s = 1.0, 0.5
    run = simulate(scenario, NAME)
    assert run.summary.all_finite and run.summary.controller == NAME
    assert run.summary.sign_switch_events is None
    assert max(run.summary.rms_error_deg) < 1.0  # it tracks
    assert np.all(np.abs(run["tau"]) <= np.asarray(scenario.torque_limits_nm) + 1e-9)

    runs = compare(scenario)
    assert list(runs) == ["pid-antiwindup", "adaptive-bounded", "saturated-rise", NAME]
    files = write_comparison(runs, str(tmp_path / "cmp"), scenario.name,
                             scenario.torque_limits_nm)
    with open(files["comparison.md"]) as f:
        text = f.read()
    assert "| computed-torque PD |" in text
    with open(files["comparison.json"]) as f:
        assert NAME in json.load(f)["controllers"]

    cases = load_cases()[:1]
    cases[0].scenario.duration_s, cases[0].scenario.steady_state_from_s = 0.6, 0.3
    results = robustness(cases)
    assert list(results[0].runs) == controller_names()
    write_robustness(results, str(tmp_path / "rob"))
    assert "computed-torque PD" in (tmp_path / "rob" / "robustness.md").read_text()
    with pytest.raises(ValueError, match="not searched"):
        gain_space(scenario, NAME)


def test_registration_is_checked():
    with pytest.raises(ValueError, match="registered already"):
        register_controller(ControllerSpec(name="saturated-rise", label="again",
                                           make=lambda scenario: None,
                                           control_is_acceleration=True))
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        unregister_controller("nope")
    assert NAME not in controller_names()  # the fixture's registration is gone
