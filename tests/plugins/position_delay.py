"""A new sensor in one file: the measured positions one control period late (a field bus's
transport delay), ``q_m(t_k) = q(t_{k-1})``, velocities passed through; a Drake
TemplateSystem, and dynamics (not a disturbance), so ``margins`` keeps it in the linear loop
and shows its phase cost, ``w T`` at the crossover ``w``."""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.assembly.registry import SensorSpec
from satrise_drake.systems.scalars import SCALARS

NAME = "position_delay"


@dataclass
class PositionDelayConfig:
    """The block ``sensors.position_delay`` (no fields: one control period of delay)."""

    def validate(self, num_joints: int, control_period_s: float = 0.0) -> "PositionDelayConfig":
        return self


@TemplateSystem.define("PositionDelay_", T_list=SCALARS)
def PositionDelay_(T):
    class PositionDelay(LeafSystem_[T]):
        def _construct(self, num_joints: int, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._n, self._period = num_joints, period
            self._input = self.DeclareVectorInputPort("state", 2 * num_joints)
            self._last = self.DeclareDiscreteState(np.zeros(num_joints))
            self.DeclareInitializationDiscreteUpdateEvent(self._Store)
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Store)
            self.DeclareVectorOutputPort("state", 2 * num_joints, self._CalcOutput)

        def _construct_copy(self, other, converter=None):
            PositionDelay._construct(self, other._n, other._period, converter=converter)

        def get_state_input_port(self):
            return self._input

        def get_state_output_port(self):
            return self.GetOutputPort("state")

        def _Store(self, context: Context, discrete_state) -> EventStatus:
            discrete_state.get_mutable_vector(self._last).SetFromVector(
                self._input.Eval(context)[: self._n])
            return EventStatus.Succeeded()

        def _CalcOutput(self, context: Context, output: BasicVector) -> None:
            x = self._input.Eval(context)
            output.SetFromVector(np.concatenate(
                [context.get_discrete_state(self._last).CopyToVector(), x[self._n:]]))

    return PositionDelay


def make(config: PositionDelayConfig, num_joints: int, control_period_s: float):
    return PositionDelay_[float](num_joints, control_period_s)


SPEC = SensorSpec(name=NAME, config_type=PositionDelayConfig, make=make, order=35,
                  disturbance=False, sampled_only=True,
                  description="positions one control period late")
