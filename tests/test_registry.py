"""The registries: a registration is checked, a controller that does not convert is refused by
``margins`` up front, and a spec crosses to a worker. The fourth controller and the new sensor
of tests/plugins run everywhere in test_plugins.py."""

import pickle

import pytest
from helpers import require, run_cli
from plugins import computed_torque
from pydrake.systems.framework import BasicVector, LeafSystem

from satrise_drake.assembly.registry import (
    ControllerSpec,
    SensorSpec,
    controller_names,
    controller_spec,
    ensure_registered,
    register_controller,
    register_sensor,
    sensor_spec,
    unregister_controller,
)

NAME = "plain-pd"


class PlainPd(LeafSystem):
    """``u = q_d'' + kp e1 + kd e1'`` as a plain LeafSystem: it simulates, it does not convert."""

    def __init__(self, n: int):
        LeafSystem.__init__(self)
        self._n = n
        self._x = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._xd = self.DeclareVectorInputPort("desired_state", 2 * n)
        self.DeclareVectorOutputPort("control", n, self._CalcControl)

    def _CalcControl(self, context, output: BasicVector) -> None:
        n, x, xd = self._n, self._x.Eval(context), self._xd.Eval(context)
        output.SetFromVector(400.0 * (xd[:n] - x[:n]) + 40.0 * (xd[n:] - x[n:]))


def make_plain(scenario, block):
    return PlainPd(scenario.num_joints)


@pytest.fixture
def plain_controller():
    spec = register_controller(ControllerSpec(name=NAME, label="plain PD", make=make_plain,
                                              control_is_acceleration=True, order=50))
    yield spec
    unregister_controller(NAME)


@pytest.mark.slow
def test_a_controller_that_does_not_convert_is_refused_by_margins(plain_controller, tmp_path,
                                                                  capsys):
    """A plain LeafSystem simulates, but it has no AutoDiffXd form: one line, before the run."""
    require("control")
    out = tmp_path / "margins"
    assert run_cli(["margins", "--controller", NAME, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "cannot be linearised" in err and "PlainPd" in err and err.count("\n") == 1
    assert not out.exists()


def test_registration_is_checked():
    with pytest.raises(ValueError, match="registered already"):
        register_controller(ControllerSpec(name="saturated-rise", label="again",
                                           make=make_plain, control_is_acceleration=True))
    with pytest.raises(ValueError, match="registered already"):
        register_sensor(SensorSpec(name="encoder", config_type=dict, make=make_plain, order=1,
                                   disturbance=True))
    with pytest.raises(ValueError, match="takes a ControllerSpec"):
        register_controller("saturated-rise")
    with pytest.raises(ValueError, match="name must be a non-empty string"):
        register_controller(ControllerSpec(name=" x", label="x", make=make_plain,
                                           control_is_acceleration=True))
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        unregister_controller("nope")
    with pytest.raises(ValueError, match="unknown sensor 'gyro'; choose from"):
        sensor_spec("gyro")
    assert NAME not in controller_names()


def test_a_spec_crosses_to_a_worker_by_pickle_and_registers_there_once():
    """What a study's task carries: the spec pickles by reference to its module, and a worker
    that lacks it registers it (and keeps a spec it has)."""
    spec = pickle.loads(pickle.dumps(computed_torque.SPEC))
    assert spec == computed_torque.SPEC and spec.make is computed_torque.make
    assert computed_torque.NAME not in controller_names()
    ensure_registered(spec)
    try:
        assert controller_spec(computed_torque.NAME) is spec
        ensure_registered(computed_torque.SPEC)  # a second time: the first is kept
        assert controller_spec(computed_torque.NAME) is spec
    finally:
        unregister_controller(computed_torque.NAME)
    shipped = controller_spec("saturated-rise")
    ensure_registered(pickle.loads(pickle.dumps(shipped)))
    assert controller_spec("saturated-rise") is shipped
