"""PID with conditional-integration anti-windup, the first baseline of section VI."""

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, Context
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.systems.law import TrackingLaw_
from satrise_drake.systems.per_joint import per_joint_arrays, positive_limits
from satrise_drake.systems.scalars import SCALARS

PID_GAIN_NAMES = ("kp", "ki", "kd")


@dataclass
class PidGains:
    """Per-joint PID gains on e1 = q_d - q, torque out."""

    # Proportional gain [N m/rad].
    kp: list[float] = field(default_factory=lambda: [300.0, 30.0])
    # Integral gain [N m/(rad s)].
    ki: list[float] = field(default_factory=lambda: [300.0, 30.0])
    # Derivative gain on e1' [N m s/rad].
    kd: list[float] = field(default_factory=lambda: [30.0, 3.0])

    @property
    def num_joints(self) -> int:
        return int(np.size(self.kp))

    def arrays(self, num_joints: int | None = None) -> dict[str, np.ndarray]:
        """The validated gains (finite, >= 0, one per joint)."""
        n = self.num_joints if num_joints is None else num_joints
        return per_joint_arrays("PID gain", self, PID_GAIN_NAMES, n, sign="nonnegative")

    def validate(self, num_joints: int) -> "PidGains":
        """Checks the gains for ``num_joints`` joints; returns self."""
        self.arrays(num_joints)
        return self


class PidTerms:
    """What the PID needs of one Context: e1 and the unsaturated torque."""

    __slots__ = ("e1", "inputs", "tau_c")

    def __init__(self, e1, tau_c, inputs):
        self.e1, self.tau_c, self.inputs = e1, tau_c, inputs


class _PidAntiWindup:
    """Per-joint PID on e1 with conditional-integration ("integral clamping") anti-windup.

    .. pydrake_system::

        name: PidAntiWindupController
        input_ports:
        - estimated_state
        - desired_state
        output_ports:
        - control
        - integral

    With ``e1 = q_d - q`` (eq. (5)) and the integral ``z`` (the state), the commanded
    torque is ``tau_c = kp e1 + ki z + kd e1'`` and ``control`` is
    ``clip(tau_c, -tau_max, tau_max)``: a torque, fed to the plant without inertia shaping.
    Anti-windup (conditional integration, after Walgama et al. [37] of the paper): joint i's
    integrator stops, ``z_i' = 0``, while ``|tau_c,i| >= tau_max,i`` *and* ``e1_i`` has the sign
    of ``tau_c,i`` (integrating would push deeper into saturation); otherwise ``z_i' = e1_i``.
    It is never reset. ``integral`` outputs ``z``. Continuous or sampled (``TrackingLaw``).

    Args:
        gains: ``PidGains``; their length sets n.
        torque_limits: ``tau_max`` per joint [N m], positive.
        period: 0 for continuous time, else the sampling period [s].
    """

    def _construct(self, gains: PidGains, torque_limits, *, period: float = 0.0,
                   converter=None):
        if not isinstance(gains, PidGains):
            raise TypeError(f"gains must be PidGains; got {type(gains).__name__}")
        g = gains.arrays()
        n = gains.num_joints
        limits = positive_limits("torque_limits", torque_limits, n)
        self._gains = gains
        self._limits = limits
        self._kp_list, self._ki_list, self._kd_list = (g[k].tolist() for k in PID_GAIN_NAMES)
        self._limit_list = limits.tolist()
        TrackingLaw_[self._scalar].__init__(self, n, np.zeros(n), period=period,
                                            converter=converter)
        self._integral = self.DeclareVectorOutputPort(
            "integral", n, self._CalcIntegral, prerequisites_of_calc={self.all_state_ticket()})

    @property
    def gains(self) -> PidGains:
        return self._gains

    @property
    def torque_limits(self) -> np.ndarray:
        return self._limits.copy()

    def get_integral_output_port(self):
        return self._integral

    def _calc_terms(self, z: list, estimated: list, desired: list, extra: dict) -> PidTerms:
        """e1, eq. (5), and the unsaturated torque tau_c."""
        n, kp, ki, kd = self._n, self._kp_list, self._ki_list, self._kd_list
        e1 = [desired[i] - estimated[i] for i in range(n)]
        tau_c = [kp[i] * e1[i] + ki[i] * z[i] + kd[i] * (desired[n + i] - estimated[n + i])
                 for i in range(n)]
        return PidTerms(e1, tau_c, (estimated, desired, extra))

    def _control_from_terms(self, terms: PidTerms) -> list:
        limits = self._limit_list
        return [min(max(tau, -limit), limit) for tau, limit in zip(terms.tau_c, limits)]

    def _derivative_from_terms(self, terms: PidTerms, context: Context) -> list:
        """``z_i' = e1_i``, or 0 while joint i is saturated and e1_i drives it further."""
        return [0.0 if (abs(tau) >= limit and e * tau > 0.0) else e
                for e, tau, limit in zip(terms.e1, terms.tau_c, self._limit_list)]

    def _CalcIntegral(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.law_state(context))


@TemplateSystem.define("PidAntiWindupController_", T_list=SCALARS)
def PidAntiWindupController_(T):
    """``PidAntiWindupController`` for the scalar type ``T`` of ``SCALARS``."""

    class PidAntiWindupController(_PidAntiWindup, TrackingLaw_[T]):
        __doc__ = _PidAntiWindup.__doc__
        _construct = _PidAntiWindup._construct

        def _construct_copy(self, other, converter=None):
            _PidAntiWindup._construct(self, other._gains, other._limits, period=other._period,
                                      converter=converter)

    return PidAntiWindupController


PidAntiWindupController = PidAntiWindupController_[None]
