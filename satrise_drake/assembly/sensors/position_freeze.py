"""A sensor fault: the measured positions frozen at their last value for an interval."""


import math
from dataclasses import dataclass

from satrise_drake.assembly.registry import SensorSpec, register_sensor
from satrise_drake.systems.sensors import PositionFreeze

# How often a continuous loop's last good reading is stored [s].
CONTINUOUS_STORE_PERIOD_S = 1e-3


@dataclass
class PositionFreezeConfig:
    """The block ``sensors.position_freeze`` of a scenario."""

    # Start of the fault [s].
    start_s: float = 0.0
    # Its length [s].
    duration_s: float = 0.05

    def validate(self, num_joints: int, control_period_s: float = 0.0) -> "PositionFreezeConfig":
        if not (math.isfinite(self.start_s) and self.start_s >= 0):
            raise ValueError(f"the fault's start_s must be >= 0; got {self.start_s}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ValueError(f"the fault's duration_s must be positive; got {self.duration_s}")
        return self


def make(config: PositionFreezeConfig, num_joints: int, control_period_s: float) -> PositionFreeze:
    return PositionFreeze(num_joints, config.start_s, config.duration_s,
                          control_period_s or CONTINUOUS_STORE_PERIOD_S)


SPEC = register_sensor(SensorSpec(
    name="position_freeze", config_type=PositionFreezeConfig, make=make, order=10,
    disturbance=True, sampled_only=False,
    description="measured positions frozen for an interval (a fault)"))
