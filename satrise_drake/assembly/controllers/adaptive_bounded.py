"""The adaptive bounded-torque controller, section VI's second baseline: its scenario block
(``AdaptiveGains``), what it applies to (the planar two-link arm of its regressor), how it is
built, its fair coordinates and its registration."""


import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.gain_space import (
    GainSpace,
    effective_inertia,
    loop_speed_bound,
    per_joint_names,
)
from satrise_drake.assembly.registry import ControllerSpec, register_controller
from satrise_drake.systems.adaptive_bounded import (
    REGRESSOR_JOINTS,
    AdaptiveBoundedTorqueController,
    AdaptiveGains,
    feedback_amplitude_available,
)
from satrise_drake.systems.trajectory import DesiredTrajectory

NAME = "adaptive-bounded"


def applies_to(scenario) -> str | None:
    """The law's regressor is the planar two-link arm's (``planar_two_link_regressor``)."""
    n = scenario.num_joints
    if n != REGRESSOR_JOINTS:
        return (f"the adaptive law has the planar two-link arm's regressor; the model has "
                f"{n} joints")
    return None


def _rescaled(gains: AdaptiveGains, scale: float, limits, bounds) -> AdaptiveGains:
    """The adaptive design for a model ``scale`` times the arm's inertia: the box of
    (p1, p2, p3) scaled, and the feedback amplitudes ``kp + kv`` set again to what the
    a-priori bound leaves under the limits (as the tuning did), with the same split and the
    same slopes ``kp lambda_p``, ``kv lambda_v`` near zero."""
    factors = np.array([scale] * 3 + [1.0, 1.0])
    lower, upper = np.asarray(gains.theta_lower) * factors, np.asarray(gains.theta_upper) * factors
    amplitude = np.asarray(gains.kp) + np.asarray(gains.kv)
    available = np.minimum(amplitude, feedback_amplitude_available(
        limits, bounds[1], bounds[2], lower, upper))
    if np.any(available <= 0):
        raise ValueError(f"controller {NAME!r}: with controller_inertia_scale {scale:g} the "
                         "feedforward alone exceeds the torque limits")
    ratio = available / amplitude
    kp, kv = np.asarray(gains.kp) * ratio, np.asarray(gains.kv) * ratio
    return dataclasses.replace(
        gains, kp=list(kp), kv=list(kv),
        lambda_p=list(np.asarray(gains.lambda_p) / ratio),
        lambda_v=list(np.asarray(gains.lambda_v) / ratio),
        theta_lower=list(lower), theta_upper=list(upper),
        theta_initial=list(np.asarray(gains.theta_initial) * factors) if gains.theta_initial else [])


def make(scenario, gains: AdaptiveGains) -> AdaptiveBoundedTorqueController:
    bounds = DesiredTrajectory(scenario.trajectory).derivative_bounds(scenario.duration_s)
    if scenario.controller_inertia_scale != 1.0:
        gains = _rescaled(gains, scenario.controller_inertia_scale,
                          np.asarray(scenario.torque_limits_nm), bounds)
    return AdaptiveBoundedTorqueController(
        gains, scenario.torque_limits_nm,
        desired_velocity_bound=bounds[1], desired_acceleration_bound=bounds[2],
        period=scenario.control_period_s)


@dataclass
class AdaptiveGainSpace(GainSpace):
    """Natural frequency and damping of the feedback's slopes, kp's share of the bounded
    amplitude, alpha and a scale on the adaptation rates."""

    # The feedback amplitude kp + kv the a-priori bound leaves under the limits.
    available: np.ndarray | None = None

    def _gains(self, x: np.ndarray) -> AdaptiveGains:
        m, w_max = self.inertia, self.w_max
        w, zeta = w_max * np.exp(x[0:2]), np.exp(x[2:4])
        share = 1.0 / (1.0 + np.exp(-x[4:6]))
        kp, kv = share * self.available, (1.0 - share) * self.available
        stiffness, damping = m * w ** 2, 2 * zeta * w * m
        base = AdaptiveGains()
        return AdaptiveGains(kp=list(kp), kv=list(kv), lambda_p=list(stiffness / kp),
                             lambda_v=list(damping / kv), alpha=[math.exp(x[6])] * 2,
                             gamma=list(np.asarray(base.gamma) * math.exp(x[7])),
                             theta_lower=base.theta_lower, theta_upper=base.theta_upper)

    def columns(self, gains: AdaptiveGains) -> dict[str, float]:
        """The searched gains (the parameter box is fixed, not searched)."""
        return {f"{name}[{i}]": float(value)
                for name in ("kp", "kv", "lambda_p", "lambda_v", "alpha", "gamma")
                for i, value in enumerate(getattr(gains, name))}


def gain_space(scenario, speed: str = "rise") -> AdaptiveGainSpace:
    """The adaptive law's search box on ``scenario`` (the two-link arm)."""
    reason = applies_to(scenario)
    if reason:
        raise ValueError(f"no gain space: {reason}")
    bounds = DesiredTrajectory(scenario.trajectory).derivative_bounds(scenario.duration_s)
    box = AdaptiveGains()
    available = feedback_amplitude_available(scenario.torque_limits_nm, bounds[1], bounds[2],
                                             box.theta_lower, box.theta_upper)
    return AdaptiveGainSpace(
        NAME, per_joint_names(["log w_n/w_max", "log zeta", "logit kp share"], 2)
        + ["log alpha", "log gamma scale"],
        lower=np.concatenate([np.log([0.02] * 2 + [0.2] * 2), [-3.0, -3.0],
                              [np.log(0.1), np.log(1e-3)]]),
        upper=np.concatenate([np.zeros(4), [3.0, 3.0], [np.log(100.0), np.log(1e3)]]),
        start=np.concatenate([np.log([0.5, 0.5, 0.7, 0.7]), [0.0, 0.0], [np.log(5.0), 0.0]]),
        inertia=effective_inertia(scenario), w_max=loop_speed_bound(scenario, speed),
        available=available)


SPEC = register_controller(ControllerSpec(
    name=NAME, label="adaptive bounded-torque", make=make, config_type=AdaptiveGains,
    control_is_acceleration=False, order=20, applies_to=applies_to,
    description="adaptive full-state feedback with a-priori torque bound (after [25])",
    paper_hardware={"rms_error_deg": (3.8232, 1.6537), "rms_torque_nm": (14.9367, 1.2360)},
    gain_space=gain_space,
))
