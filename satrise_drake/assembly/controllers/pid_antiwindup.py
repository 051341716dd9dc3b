"""The PID with conditional-integration anti-windup, section VI's first baseline: its
scenario block (``PidGains``), how it is built, its fair gains and its registration."""


from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.gain_space import (
    GainSpace,
    effective_inertia,
    loop_speed_bound,
    per_joint_names,
)
from satrise_drake.assembly.registry import ControllerSpec, register_controller
from satrise_drake.systems.pid_antiwindup import PID_GAIN_NAMES, PidAntiWindupController, PidGains

NAME = "pid-antiwindup"


def make(scenario, gains: PidGains) -> PidAntiWindupController:
    return PidAntiWindupController(gains, scenario.torque_limits_nm,
                                   period=scenario.control_period_s)


@dataclass
class PidGainSpace(GainSpace):
    """``m s^3 + kd s^2 + kp s + ki = m (s + w1)(s^2 + 2 zeta w2 s + w2^2)`` per joint,
    ``x = log(w1 / w_max, w2 / w_max, zeta)`` (each n entries)."""

    def _gains(self, x: np.ndarray) -> PidGains:
        n = self.inertia.size
        m, w_max = self.inertia, self.w_max
        w1, w2, zeta = w_max * np.exp(x[:n]), w_max * np.exp(x[n:2 * n]), np.exp(x[2 * n:])
        return PidGains(kd=list(m * (w1 + 2 * zeta * w2)),
                        kp=list(m * (2 * zeta * w1 * w2 + w2 ** 2)),
                        ki=list(m * w1 * w2 ** 2))

    def columns(self, gains: PidGains) -> dict[str, float]:
        return {f"{name}[{i}]": float(value) for name in PID_GAIN_NAMES
                for i, value in enumerate(getattr(gains, name))}


def gain_space(scenario, speed: str = "rise") -> PidGainSpace:
    """The PID's search box on ``scenario``: per joint ``log(w1 / w_max)`` and ``log(w2 /
    w_max)`` in ``[log 0.02, 0]``, ``log zeta`` in ``[log 0.2, 0]``."""
    n = scenario.num_joints
    return PidGainSpace(
        NAME, per_joint_names(["log w1/w_max", "log w2/w_max", "log zeta"], n),
        lower=np.log([0.02] * 2 * n + [0.2] * n), upper=np.zeros(3 * n),
        start=np.log([0.5] * 2 * n + [0.7] * n),
        inertia=effective_inertia(scenario), w_max=loop_speed_bound(scenario, speed))


def fair_gains(scenario) -> PidGains:
    """The fair rule, where a scenario gives no PID block: each joint's closed loop
    ``m (s + w)^3`` with ``w`` the saturated RISE loop's speed (the box's corner, where the
    tuning found the shipped gains on the paper's arm)."""
    space = gain_space(scenario)
    return space.gains(space.upper)


SPEC = register_controller(ControllerSpec(
    name=NAME, label="PID with anti-windup", make=make, config_type=PidGains,
    control_is_acceleration=False, order=10, fair_config=fair_gains,
    description="PID with conditional-integration anti-windup [37]",
    paper_hardware={"rms_error_deg": (8.3857, 1.4096), "rms_torque_nm": (14.5630, 1.8732)},
    gain_space=gain_space,
))
