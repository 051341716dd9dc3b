"""Adaptive full-state feedback with an a-priori torque bound, the second baseline of section VI.

The paper compares against Dixon, de Queiroz, Dawson and Zhang, "Tracking control of robot
manipulators with bounded torque inputs" (Robotica 1999). Its equations are not at hand, so
this law is *reconstructed* from the class that paper belongs to (see
``AdaptiveBoundedTorqueController``); it is not a transcription.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, Context
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.systems.box import project_derivative
from satrise_drake.systems.law import TrackingLaw_
from satrise_drake.systems.per_joint import per_joint_arrays, positive_limits
from satrise_drake.systems.scalars import SCALARS

PARAMETER_NAMES = ("p1", "p2", "p3", "fd1", "fd2")


# The joints of the arm the regressor is written for.
REGRESSOR_JOINTS = 2


def regressor_rows(q, qdot, qddot, functions=math) -> list:
    """``Y`` with ``Y theta = M(q) q'' + V_m(q, q') q' + F_d q'`` for the planar two-link arm,
    as rows of scalars, with the ``cos`` and ``sin`` of ``functions`` (Python's ``math`` on
    the law's hot path, ``pydrake.math`` on ``AutoDiffXd``, numpy for arrays).

    ``theta = (p1, p2, p3, f_d1, f_d2)``, ``M = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]``,
    ``V_m = [[-p3 s2 q2', -p3 s2 (q1' + q2')], [p3 s2 q1', 0]]``.
    """
    c2, s2 = functions.cos(q[1]), functions.sin(q[1])
    return [
        [qddot[0], qddot[1], c2 * (2 * qddot[0] + qddot[1]) - s2 * (2 * qdot[0] * qdot[1]
                                                                   + qdot[1] ** 2), qdot[0], 0.0],
        [0.0, qddot[0] + qddot[1], c2 * qddot[0] + s2 * qdot[0] ** 2, 0.0, qdot[1]],
    ]


def planar_two_link_regressor(q, qdot, qddot) -> np.ndarray:
    """``regressor_rows`` as a 2 x 5 array."""
    return np.array(regressor_rows(q, qdot, qddot, np), dtype=float)


def regressor_bound(velocity_bound, acceleration_bound) -> np.ndarray:
    """Entrywise ``sup |Y_d|`` given ``|q_d,i'| <= V_i`` and ``|q_d,i''| <= A_i`` (``|c2|, |s2| <= 1``)."""
    v1, v2 = velocity_bound
    a1, a2 = acceleration_bound
    return np.array([
        [a1, a2, 2 * a1 + a2 + 2 * v1 * v2 + v2 ** 2, v1, 0.0],
        [0.0, a1 + a2, a1 + v1 ** 2, 0.0, v2],
    ])


def feedforward_bound(velocity_bound, acceleration_bound, theta_lower,
                      theta_upper) -> np.ndarray:
    """The a-priori bound on the feedforward ``|Y_d theta_hat|_i``:
    ``sum_j sup|Y_d,ij| max(|theta_lower_j|, |theta_upper_j|)`` per joint."""
    theta_max = np.maximum(np.abs(np.asarray(theta_lower, dtype=float)),
                           np.abs(np.asarray(theta_upper, dtype=float)))
    return regressor_bound(velocity_bound, acceleration_bound) @ theta_max


def feedback_amplitude_available(torque_limits, velocity_bound, acceleration_bound,
                                 theta_lower, theta_upper, margin: float = 0.999) -> np.ndarray:
    """What the a-priori bound leaves for the feedback amplitudes ``K_p + K_v`` under the
    torque limits: ``margin (tau_max - feedforward_bound)`` per joint (``margin`` keeps the
    bound strictly below the limits)."""
    return margin * (np.asarray(torque_limits, dtype=float) - feedforward_bound(
        velocity_bound, acceleration_bound, theta_lower, theta_upper))


@dataclass
class AdaptiveGains:
    """Gains and parameter box of the adaptive bounded-torque controller (the planar
    two-link arm, ``REGRESSOR_JOINTS``)."""

    # Amplitude of the position feedback k_p Tanh(lambda_p e1) [N m].
    kp: list[float] = field(default_factory=lambda: [10.0, 4.0])
    # Amplitude of the velocity feedback k_v Tanh(lambda_v e1') [N m].
    kv: list[float] = field(default_factory=lambda: [5.0, 2.0])
    # Slope of the position feedback near zero [1/rad] (the gain there is kp lambda_p).
    lambda_p: list[float] = field(default_factory=lambda: [20.0, 20.0])
    # Slope of the velocity feedback near zero [s/rad].
    lambda_v: list[float] = field(default_factory=lambda: [5.0, 5.0])
    # Weight of Tanh(e1) in the adaptation error e1' + alpha Tanh(e1) [1/s].
    alpha: list[float] = field(default_factory=lambda: [5.0, 5.0])
    # Adaptation rates, one per parameter (p1, p2, p3, f_d1, f_d2).
    gamma: list[float] = field(default_factory=lambda: [1.0, 0.1, 0.1, 5.0, 0.5])
    # Lower corner of the parameter box.
    theta_lower: list[float] = field(default_factory=lambda: [0.5, 0.045, 0.0, 0.0, 0.0])
    # Upper corner of the parameter box.
    theta_upper: list[float] = field(default_factory=lambda: [1.6, 0.135, 0.02, 10.0, 1.5])
    # theta_hat(0); empty means the middle of the box.
    theta_initial: list[float] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        """The validated gains; raises ValueError naming the first bad one."""
        out = per_joint_arrays("adaptive gain", self, ("kp", "kv", "lambda_p", "lambda_v", "alpha"),
                               2, sign="positive")
        out.update(per_joint_arrays("adaptive gain", self, ("gamma",), 5, sign="positive"))
        out.update(per_joint_arrays("adaptive parameter box", self, ("theta_lower", "theta_upper"),
                                    5))
        if np.any(out["theta_lower"] > out["theta_upper"]):
            raise ValueError("adaptive parameter box needs theta_lower <= theta_upper")
        if self.theta_initial:
            theta0 = per_joint_arrays("adaptive parameter box", self, ("theta_initial",), 5)
            theta0 = theta0["theta_initial"]
            if np.any(theta0 < out["theta_lower"]) or np.any(theta0 > out["theta_upper"]):
                raise ValueError("adaptive 'theta_initial' must lie inside the parameter box")
        else:
            theta0 = 0.5 * (out["theta_lower"] + out["theta_upper"])
        out["theta_initial"] = theta0
        return out

    def validate(self, num_joints: int = REGRESSOR_JOINTS) -> "AdaptiveGains":
        """Checks the gains (a law of the planar two-link arm); returns self."""
        if num_joints != REGRESSOR_JOINTS:
            raise ValueError(f"the adaptive law is written for the planar two-link arm; got "
                             f"{num_joints} joints")
        self.arrays()
        return self


class AdaptiveTerms:
    """What the adaptive law needs of one Context: e1, e1' and ``Y_d``."""

    __slots__ = ("e1", "e1dot", "inputs", "theta", "y_d")

    def __init__(self, e1, e1dot, y_d, theta, inputs):
        self.e1, self.e1dot, self.y_d, self.theta, self.inputs = e1, e1dot, y_d, theta, inputs


class _AdaptiveBoundedTorque:
    r"""Adaptive full-state feedback with a torque bound known a priori (reconstructed).

    .. pydrake_system::

        name: AdaptiveBoundedTorqueController
        input_ports:
        - estimated_state
        - desired_state
        - desired_acceleration
        output_ports:
        - control
        - theta_hat

    This law is reconstructed from the class of Dixon, de Queiroz, Dawson and Zhang
    (Robotica 1999, reference [25] of the paper), whose own equations are not at hand:
    a desired-trajectory feedforward with adapted parameters, Tanh-saturated feedback, and a
    projection that keeps the estimates in a known box. With ``e1 = q_d - q``, the regressor
    ``Y_d = Y(q_d, q_d', q_d'')`` of the planar arm (``planar_two_link_regressor``) and
    ``theta = (p1, p2, p3, f_d1, f_d2)``::

        tau        = Y_d theta_hat + K_p Tanh(Lambda_p e1) + K_v Tanh(Lambda_v e1')
        theta_hat' = Proj_box( Gamma Y_d^T (e1' + alpha Tanh(e1)) )

    ``Proj_box`` zeroes the components that would leave ``[theta_lower, theta_upper]``.
    Because ``Y_d`` depends on the desired trajectory only, the torque is bounded in
    advance::

        |tau_i| <= sum_j sup|Y_d,ij| max(|theta_lower_j|, |theta_upper_j|) + k_p,i + k_v,i

    The constructor evaluates this bound from the bounds on ``|q_d'|`` and ``|q_d''|`` and
    refuses gains whose bound exceeds the torque limits. ``control`` is the torque (no
    inertia shaping); ``theta_hat`` the estimates, which are the state. Continuous or
    sampled (``TrackingLaw``).

    Args:
        gains: ``AdaptiveGains`` (gains, box, initial estimate).
        torque_limits: per joint [N m].
        desired_velocity_bound: ``sup |q_d,i'|`` per joint [rad/s].
        desired_acceleration_bound: ``sup |q_d,i''|`` per joint [rad/s^2].
        period: 0 for continuous time, else the sampling period [s].
    """

    def _construct(self, gains: AdaptiveGains, torque_limits, desired_velocity_bound,
                   desired_acceleration_bound, *, period: float = 0.0, converter=None):
        if not isinstance(gains, AdaptiveGains):
            raise TypeError(f"gains must be AdaptiveGains; got {type(gains).__name__}")
        g = gains.arrays()
        self._gains = gains
        self._kp, self._kv = g["kp"], g["kv"]
        self._lambda_p, self._lambda_v, self._alpha = g["lambda_p"], g["lambda_v"], g["alpha"]
        self._gamma = g["gamma"]
        self._lower, self._upper = g["theta_lower"], g["theta_upper"]
        limits = positive_limits("torque_limits", torque_limits, 2)
        bounds = [np.asarray(b, dtype=float) for b in (desired_velocity_bound,
                                                       desired_acceleration_bound)]
        self._limits_and_bounds = (torque_limits, desired_velocity_bound,
                                   desired_acceleration_bound)
        if any(b.shape != (2,) or np.any(b < 0) or not np.all(np.isfinite(b)) for b in bounds):
            raise ValueError("desired trajectory bounds must hold 2 finite numbers >= 0 each")
        self._torque_bound = (feedforward_bound(*bounds, self._lower, self._upper)
                              + self._kp + self._kv)
        if np.any(self._torque_bound > limits):
            raise ValueError(
                "adaptive controller: a-priori torque bound "
                f"({', '.join(f'{b:.2f}' for b in self._torque_bound)}) N m exceeds the limits "
                f"({', '.join(f'{b:g}' for b in limits)}) N m; lower kp, kv or the parameter box")
        self._kp_list, self._kv_list = self._kp.tolist(), self._kv.tolist()
        self._lambda_p_list, self._lambda_v_list = self._lambda_p.tolist(), self._lambda_v.tolist()
        self._alpha_list, self._gamma_list = self._alpha.tolist(), self._gamma.tolist()
        self._lower_list, self._upper_list = self._lower.tolist(), self._upper.tolist()
        TrackingLaw_[self._scalar].__init__(self, 2, g["theta_initial"], period=period,
                                            extra_inputs=(("desired_acceleration", 2),),
                                            converter=converter)
        self._theta = self.DeclareVectorOutputPort(
            "theta_hat", 5, self._CalcTheta, prerequisites_of_calc={self.all_state_ticket()})

    @property
    def gains(self) -> AdaptiveGains:
        return self._gains

    @property
    def torque_bound(self) -> np.ndarray:
        """The a-priori bound on |tau_i| [N m]."""
        return self._torque_bound.copy()

    def get_desired_acceleration_input_port(self):
        return self.GetInputPort("desired_acceleration")

    def get_theta_hat_output_port(self):
        return self._theta

    def estimates(self, context: Context) -> np.ndarray:
        """theta_hat: the state, clamped to the box (an integrator step may overshoot a face
        by a rounding amount; the law and the output always use the clamped value)."""
        return np.array(self._clamp(self._state_list(context)))

    def _clamp(self, theta: list) -> list:
        return [min(max(value, low), high)
                for value, low, high in zip(theta, self._lower_list, self._upper_list)]

    def _calc_terms(self, theta: list, estimated: list, desired: list,
                    extra: dict) -> AdaptiveTerms:
        """e1, e1' and the regressor on the desired trajectory, ``Y_d``."""
        y_d = regressor_rows(desired[:2], desired[2:], extra["desired_acceleration"],
                             self._math)
        e1 = [desired[0] - estimated[0], desired[1] - estimated[1]]
        e1dot = [desired[2] - estimated[2], desired[3] - estimated[3]]
        return AdaptiveTerms(e1, e1dot, y_d, theta, (estimated, desired, extra))

    def _control_from_terms(self, terms: AdaptiveTerms) -> list:
        """``Y_d theta_hat + K_p Tanh(Lambda_p e1) + K_v Tanh(Lambda_v e1')``."""
        theta, tanh = self._clamp(terms.theta), self._math.tanh
        kp, kv, lp, lv = self._kp_list, self._kv_list, self._lambda_p_list, self._lambda_v_list
        return [sum(y * p for y, p in zip(terms.y_d[i], theta))
                + kp[i] * tanh(lp[i] * terms.e1[i]) + kv[i] * tanh(lv[i] * terms.e1dot[i])
                for i in range(2)]

    def _derivative_from_terms(self, terms: AdaptiveTerms, context: Context) -> list:
        """``Proj_box(Gamma Y_d^T (e1' + alpha Tanh(e1)))``."""
        alpha, tanh = self._alpha_list, self._math.tanh
        error = [terms.e1dot[i] + alpha[i] * tanh(terms.e1[i]) for i in range(2)]
        y_d = terms.y_d
        update = [rate * (y_d[0][j] * error[0] + y_d[1][j] * error[1])
                  for j, rate in enumerate(self._gamma_list)]
        return project_derivative(terms.theta, update, self._lower_list, self._upper_list)

    def _CalcTheta(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.estimates(context))



@TemplateSystem.define("AdaptiveBoundedTorqueController_", T_list=SCALARS)
def AdaptiveBoundedTorqueController_(T):
    """``AdaptiveBoundedTorqueController`` for the scalar type ``T`` of ``SCALARS``."""

    class AdaptiveBoundedTorqueController(_AdaptiveBoundedTorque, TrackingLaw_[T]):
        __doc__ = _AdaptiveBoundedTorque.__doc__
        _construct = _AdaptiveBoundedTorque._construct

        def _construct_copy(self, other, converter=None):
            _AdaptiveBoundedTorque._construct(self, other._gains, *other._limits_and_bounds,
                                              period=other._period, converter=converter)

    return AdaptiveBoundedTorqueController


AdaptiveBoundedTorqueController = AdaptiveBoundedTorqueController_[None]
