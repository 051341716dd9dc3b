"""A fourth controller in one file: computed-torque PD, ``u = q_d'' + kd e1' + kp e1`` (an
acceleration, so the loop applies ``tau = M_hat(q) u``), a Drake TemplateSystem so that
``margins`` linearises it. Its block is ``controllers.computed-torque``; without one, its
fair rule is each joint critically damped at the saturated RISE loop's speed."""

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.assembly.gain_space import loop_speed_bound
from satrise_drake.assembly.registry import ControllerSpec
from satrise_drake.systems.per_joint import per_joint_arrays
from satrise_drake.systems.scalars import SCALARS

NAME = "computed-torque"


@dataclass
class ComputedTorqueConfig:
    """The block ``controllers.computed-torque``: per-joint gains."""

    # Stiffness [1/s^2] and damping [1/s] of each joint's error.
    kp: list[float] = field(default_factory=lambda: [400.0, 400.0])
    kd: list[float] = field(default_factory=lambda: [40.0, 40.0])

    def validate(self, num_joints: int) -> "ComputedTorqueConfig":
        per_joint_arrays("computed-torque gain", self, ("kp", "kd"), num_joints,
                         sign="positive")
        return self


@TemplateSystem.define("ComputedTorquePd_", T_list=SCALARS)
def ComputedTorquePd_(T):
    class ComputedTorquePd(LeafSystem_[T]):
        def _construct(self, kp, kd, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._kp, self._kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
            n = self._kp.size
            self._n = n
            self._x = self.DeclareVectorInputPort("estimated_state", 2 * n)
            self._xd = self.DeclareVectorInputPort("desired_state", 2 * n)
            self._qdd = self.DeclareVectorInputPort("desired_acceleration", n)
            self.DeclareVectorOutputPort("control", n, self._CalcControl)

        def _construct_copy(self, other, converter=None):
            ComputedTorquePd._construct(self, other._kp, other._kd, converter=converter)

        def _CalcControl(self, context: Context, output: BasicVector) -> None:
            n, x, xd = self._n, self._x.Eval(context), self._xd.Eval(context)
            output.SetFromVector(self._qdd.Eval(context) + self._kp * (xd[:n] - x[:n])
                                 + self._kd * (xd[n:] - x[n:]))

    return ComputedTorquePd


def make(scenario, config: ComputedTorqueConfig):
    return ComputedTorquePd_[float](config.kp, config.kd)


def fair_gains(scenario) -> ComputedTorqueConfig:
    w = loop_speed_bound(scenario)
    return ComputedTorqueConfig(kp=list(w ** 2), kd=list(2 * w))


SPEC = ControllerSpec(name=NAME, label="computed-torque PD", make=make,
                      config_type=ComputedTorqueConfig, control_is_acceleration=True,
                      order=40, fair_config=fair_gains)
