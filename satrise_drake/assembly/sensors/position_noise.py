"""Gaussian noise on the measured positions, a new draw every control period."""


from dataclasses import dataclass

from satrise_drake.assembly.registry import SensorSpec, register_sensor
from satrise_drake.systems.sensors import PositionNoise, check_noise


@dataclass
class PositionNoiseConfig:
    """The block ``sensors.position_noise`` of a scenario."""

    # Standard deviation on every joint [rad].
    std_rad: float = 1.0e-5
    # Seed of the draws (a run is a pure function of it).
    seed: int = 0

    def validate(self, num_joints: int, control_period_s: float = 0.0) -> "PositionNoiseConfig":
        check_noise(self.std_rad, num_joints, self.seed)
        return self


def make(config: PositionNoiseConfig, num_joints: int, control_period_s: float) -> PositionNoise:
    return PositionNoise(num_joints, config.std_rad, control_period_s, seed=config.seed)


SPEC = register_sensor(SensorSpec(
    name="position_noise", config_type=PositionNoiseConfig, make=make, order=20,
    disturbance=True, description="Gaussian noise on the measured positions"))
