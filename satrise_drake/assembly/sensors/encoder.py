"""Encoders: positions rounded to whole counts (the testbed's 614,400 per revolution)."""


from dataclasses import dataclass

from satrise_drake.assembly.registry import SensorSpec, register_sensor
from satrise_drake.systems.sensors import EncoderQuantizer, check_counts


@dataclass
class EncoderConfig:
    """The block ``sensors.encoder`` of a scenario."""

    # Counts per revolution of every joint's encoder (614,400 on the paper's testbed).
    counts_per_rev: float = 614400.0

    def validate(self, num_joints: int, control_period_s: float = 0.0) -> "EncoderConfig":
        check_counts(self.counts_per_rev, num_joints)
        return self


def make(config: EncoderConfig, num_joints: int, control_period_s: float) -> EncoderQuantizer:
    return EncoderQuantizer(num_joints, config.counts_per_rev)


SPEC = register_sensor(SensorSpec(
    name="encoder", config_type=EncoderConfig, make=make, order=30, disturbance=True,
    description="positions rounded to whole encoder counts"))
