"""The shipped sensors, one module each (its scenario block, how it is built, its place in
the chain); importing a module registers its sensor. This list is the registry's: a new
sensor is a new module here and its name below (docs/contributing.md)."""

from satrise_drake.assembly.sensors import (
    encoder,
    position_freeze,
    position_noise,
    velocity_estimate,
)

__all__ = ["encoder", "position_freeze", "position_noise", "velocity_estimate"]
