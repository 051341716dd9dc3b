"""Coordinates in which the baselines' gains are searched fairly (docs/comparison.md, "Fair gains").

"Each controller was tuned to achieve the best possible performance, given the saturation
bounds." In an ideal simulation any baseline improves with more gain without end, so gains
are searched at equal loop speed: each joint's linearised closed loop may be no faster than
the saturated RISE law's with the paper's gains (the largest ``|pole|`` of its loop, linearised
from the scenario's Drake diagram by ``joint_poles``), or, with ``speed="hardware"``, than
half the 1 kHz rate.

- PID, per joint: ``m s^3 + kd s^2 + kp s + ki = m (s + w1)(s^2 + 2 zeta w2 s + w2^2)``,
  ``x = log(w1 / w_max, w2 / w_max, zeta)``;
- adaptive, per joint: the feedback's slope near zero, ``kp lambda_p`` and ``kv lambda_v``,
  gives ``m s^2 + kv lambda_v s + kp lambda_p`` of natural frequency ``w_n <= w_max`` and
  damping ``zeta``; ``x = log(w_n / w_max, zeta)``, the logit of kp's share of the bounded
  amplitude the a-priori bound leaves under the torque limit, log alpha, and the log of a
  scale on the adaptation rates;

with ``m_i`` the arm's effective inertia of joint i (its smallest ``1/(M^-1)_ii``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.arm import load_arm
from satrise_drake.assembly.linearization import joint_poles
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.systems.adaptive_bounded import AdaptiveGains, feedback_amplitude_available
from satrise_drake.systems.pid_antiwindup import PidGains
from satrise_drake.systems.trajectory import DesiredTrajectory

HARDWARE_SPEED_RAD_S = 500.0  # 0.5 / T at the hardware's 1 kHz
SPEEDS = ("rise", "hardware")  # the loop-speed bounds of ``loop_speed_bound``


def effective_inertia(scenario: Scenario) -> np.ndarray:
    """``min_q 1 / (M^-1)_ii``: the inertia joint i feels with the other joint free."""
    plant = load_arm(scenario.model)
    context = plant.CreateDefaultContext()
    n = plant.num_velocities()
    worst = np.full(n, np.inf)
    for q_last in np.linspace(-np.pi, np.pi, 73):
        plant.SetPositions(context, np.r_[np.zeros(n - 1), q_last])
        worst = np.minimum(worst, 1.0 / np.diag(np.linalg.inv(plant.CalcMassMatrix(context))))
    return worst


def loop_speed_bound(scenario: Scenario, speed: str = "rise") -> np.ndarray:
    """Per joint, the fastest closed loop a baseline may have [rad/s]."""
    if speed == "rise":
        return np.array([np.abs(p).max() for p in joint_poles(scenario, "saturated-rise")])
    if speed == "hardware":
        return np.full(len(scenario.initial_position_deg), HARDWARE_SPEED_RAD_S)
    raise ValueError(f"speed must be one of {', '.join(SPEEDS)}; got {speed!r}")


@dataclass
class GainSpace:
    """A box of search coordinates ``x`` and the map from ``x`` to a controller's gains
    (a subclass per controller writes ``_gains``)."""

    controller: str
    # The scenario field the gains go to.
    field: str
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    inertia: np.ndarray
    w_max: np.ndarray

    def gains(self, x):
        """The gains at ``x`` (clipped onto the box)."""
        return self._gains(np.clip(np.asarray(x, dtype=float), self.lower, self.upper))

    def _gains(self, x: np.ndarray):
        raise NotImplementedError


@dataclass
class PidGainSpace(GainSpace):
    """``m s^3 + kd s^2 + kp s + ki = m (s + w1)(s^2 + 2 zeta w2 s + w2^2)`` per joint."""

    def _gains(self, x: np.ndarray) -> PidGains:
        m, w_max = self.inertia, self.w_max
        w1, w2, zeta = w_max * np.exp(x[0:2]), w_max * np.exp(x[2:4]), np.exp(x[4:6])
        return PidGains(kd=list(m * (w1 + 2 * zeta * w2)),
                        kp=list(m * (2 * zeta * w1 * w2 + w2 ** 2)),
                        ki=list(m * w1 * w2 ** 2))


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


def _two_joints(scenario: Scenario) -> None:
    if len(scenario.initial_position_deg) != 2:
        raise ValueError("the gain search is written for the two-link arm")


def pid_gain_space(scenario: Scenario, speed: str = "rise") -> PidGainSpace:
    """The PID's search box on ``scenario`` (two joints): ``x = log(w1 / w_max, w2 / w_max,
    zeta)`` per joint."""
    _two_joints(scenario)
    return PidGainSpace(
        "pid-antiwindup", "pid_antiwindup",
        ["log w1/w_max [0]", "log w1/w_max [1]", "log w2/w_max [0]", "log w2/w_max [1]",
         "log zeta [0]", "log zeta [1]"],
        lower=np.log([0.02] * 4 + [0.2] * 2), upper=np.zeros(6),
        start=np.log([0.5, 0.5, 0.5, 0.5, 0.7, 0.7]),
        inertia=effective_inertia(scenario), w_max=loop_speed_bound(scenario, speed))


def adaptive_gain_space(scenario: Scenario, speed: str = "rise") -> AdaptiveGainSpace:
    """The adaptive law's search box on ``scenario`` (two joints)."""
    _two_joints(scenario)
    bounds = DesiredTrajectory(scenario.trajectory).derivative_bounds(scenario.duration_s)
    box = AdaptiveGains()
    available = feedback_amplitude_available(scenario.torque_limits_nm, bounds[1], bounds[2],
                                             box.theta_lower, box.theta_upper)
    return AdaptiveGainSpace(
        "adaptive-bounded", "adaptive_bounded",
        ["log w_n/w_max [0]", "log w_n/w_max [1]", "log zeta [0]", "log zeta [1]",
         "logit kp share [0]", "logit kp share [1]", "log alpha", "log gamma scale"],
        lower=np.concatenate([np.log([0.02] * 2 + [0.2] * 2), [-3.0, -3.0],
                              [np.log(0.1), np.log(1e-3)]]),
        upper=np.concatenate([np.zeros(4), [3.0, 3.0], [np.log(100.0), np.log(1e3)]]),
        start=np.concatenate([np.log([0.5, 0.5, 0.7, 0.7]), [0.0, 0.0], [np.log(5.0), 0.0]]),
        inertia=effective_inertia(scenario), w_max=loop_speed_bound(scenario, speed),
        available=available)
