"""Velocity from the sampled positions by backward difference, optionally low-passed (the
authors' real-time program: a second-order Butterworth filter)."""


from dataclasses import dataclass

from satrise_drake.assembly.registry import SensorSpec, register_sensor
from satrise_drake.systems.sensors import BackwardDifferenceVelocity, butterworth_coefficients


@dataclass
class VelocityEstimateConfig:
    """The block ``sensors.velocity_estimate`` of a scenario."""

    # Cut-off of the second-order low-pass on the backward difference [Hz]; 0 = no filter.
    filter_cutoff_hz: float = 0.0
    # Damping of that filter (0.7071: Butterworth).
    filter_damping: float = 0.7071067811865476

    def validate(self, num_joints: int,
                 control_period_s: float = 0.0) -> "VelocityEstimateConfig":
        if self.filter_cutoff_hz < 0:
            raise ValueError(f"velocity filter cutoff must be >= 0 (0: none); got "
                             f"{self.filter_cutoff_hz}")
        if self.filter_cutoff_hz and control_period_s > 0:
            butterworth_coefficients(self.filter_cutoff_hz, self.filter_damping,
                                     control_period_s)
        return self


def make(config: VelocityEstimateConfig, num_joints: int,
         control_period_s: float) -> BackwardDifferenceVelocity:
    return BackwardDifferenceVelocity(num_joints, control_period_s,
                                      cutoff_hz=config.filter_cutoff_hz or None,
                                      damping=config.filter_damping)


SPEC = register_sensor(SensorSpec(
    name="velocity_estimate", config_type=VelocityEstimateConfig, make=make, order=40,
    disturbance=False,
    description="velocity by backward difference of the measured positions, low-passed"))
