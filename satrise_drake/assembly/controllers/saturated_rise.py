"""The saturated RISE law (eqs. (5)-(8), (11), (12)) as the package runs it: its scenario
block, how it is built from a scenario, and its registration."""


import os
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.registry import ControllerSpec, register_controller
from satrise_drake.systems.gains import GAIN_NAMES, SaturatedRiseGains, StateProjection
from satrise_drake.systems.saturated_rise import (
    SIGNALS,
    SaturatedRiseController,
    check_sign_mode,
    initial_filter_vector,
)


@dataclass
class SaturatedRiseConfig:
    """The block ``controllers.saturated-rise`` of a scenario."""

    # Per-joint gains, eqs. (6)-(8), (11), (12); left out: none yet, which `satrise-drake
    # design` proposes from the arm (a scenario without them, or with another arm's, is what
    # design starts from; simulate and compare refuse it).
    gains: SaturatedRiseGains = field(default_factory=SaturatedRiseGains.none)
    # How e_f and v are kept finite (see StateProjection).
    projection: StateProjection = field(default_factory=StateProjection)
    # "witness" (sign held as a mode, flipped by witness functions) or "plain" (SIGN_MODES).
    sign_mode: str = "witness"
    # e_f(0) per joint [-]; empty means 0 (section VI).
    initial_e_f: list[float] = field(default_factory=list)
    # v(0) per joint [-]; empty means 0, so that u(0) = 0 (section VI).
    initial_v: list[float] = field(default_factory=list)

    def validate(self, num_joints: int) -> "SaturatedRiseConfig":
        """Checks the block with the controller's own checks; returns self. Gains left out,
        or given for another number of joints, pass (``design`` starts from them; ``make``
        refuses to run them); given gains must agree among themselves."""
        if self.gains.given:
            missing = [name for name in GAIN_NAMES if not np.size(getattr(self.gains, name))]
            if missing:
                raise ValueError(f"gains {', '.join(map(repr, missing))} are not given: give all "
                                 "six, or none (`satrise-drake design` proposes them)")
            self.gains.validate()
        self.projection.validate()
        check_sign_mode(self.sign_mode)
        for name in ("initial_e_f", "initial_v"):
            initial_filter_vector(name, getattr(self, name), num_joints)
        return self


def make(scenario, config: SaturatedRiseConfig) -> SaturatedRiseController:
    n = scenario.num_joints
    if not config.gains.given or config.gains.num_joints != n:
        held = (f"gains for {config.gains.num_joints} joints" if config.gains.given
                else "no gains")
        raise ValueError(
            f"scenario 'controllers.saturated-rise' has {held}, the arm "
            f"{os.path.basename(scenario.model)!r} has {n} joints: `satrise-drake design "
            f"--scenario {scenario.name} --out DIR` proposes them from the arm, then run with "
            "--gains DIR/gains.yaml")
    config.gains.validate(n)
    return SaturatedRiseController(
        config.gains,
        projection=config.projection,
        sign_mode=config.sign_mode,
        initial_e_f=config.initial_e_f or None,
        initial_v=config.initial_v or None,
        period=scenario.control_period_s,
    )


def unpack(port: str, data: np.ndarray, n: int) -> dict[str, np.ndarray]:
    """``signals`` (``SIGNALS``, n each) as arrays; ``e1`` a run has already."""
    if port == "signals":
        return {name: data[:, k * n:(k + 1) * n] for k, name in enumerate(SIGNALS)
                if name != "e1"}
    return {port: data}


def switch_counts(system: SaturatedRiseController, context) -> list[int]:
    return system.switch_counts(context).tolist()


def control_bound(config: SaturatedRiseConfig) -> list[float]:
    """``|u_i| <= gamma1_i``, eq. (11)."""
    return list(config.gains.gamma1)


SPEC = register_controller(ControllerSpec(
    name="saturated-rise", label="saturated RISE", make=make, config_type=SaturatedRiseConfig,
    control_is_acceleration=True, order=30,
    description="saturated RISE, eqs. (11), (12), with tau = M_hat(q) u",
    unpack=unpack, switch_counts=switch_counts, control_bound=control_bound,
    paper_hardware={"rms_error_deg": (0.1607, 0.2889), "rms_torque_nm": (14.3363, 1.1883)},
))
