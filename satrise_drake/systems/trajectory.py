"""The desired trajectory of section VI with analytic derivatives (Assumption 2)."""

import math
from dataclasses import dataclass, field
from math import comb

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from satrise_drake.systems.per_joint import per_joint_arrays

TRAJECTORY_FIELDS = ("offset_deg", "amplitude_deg", "frequency_rad_s", "ramp_per_s3")


@dataclass
class TrajectoryParams:
    """``q_d,i(t) = (offset_i + amplitude_i sin(frequency_i t)) (1 - exp(-ramp_i t^3))``.

    Angles in degrees, as the paper writes them; the defaults are section VI's trajectory
    ``q_d1 = q_d2 = (45 + 60 sin 2t)(1 - exp(-0.01 t^3))`` deg.
    """

    # Constant part [deg].
    offset_deg: list[float] = field(default_factory=lambda: [45.0, 45.0])
    # Amplitude of the sine [deg].
    amplitude_deg: list[float] = field(default_factory=lambda: [60.0, 60.0])
    # Angular frequency of the sine [rad/s].
    frequency_rad_s: list[float] = field(default_factory=lambda: [2.0, 2.0])
    # Rate c of the start-up ramp 1 - exp(-c t^3) [1/s^3]; 0 means no trajectory.
    ramp_per_s3: list[float] = field(default_factory=lambda: [0.01, 0.01])

    @property
    def num_joints(self) -> int:
        return int(np.size(self.offset_deg))

    def arrays(self, num_joints: int | None = None) -> dict[str, np.ndarray]:
        n = self.num_joints if num_joints is None else num_joints
        out = per_joint_arrays("trajectory", self, TRAJECTORY_FIELDS, n)
        if np.any(out["ramp_per_s3"] < 0):
            raise ValueError("trajectory 'ramp_per_s3' must be >= 0")
        return out


class DesiredTrajectory(LeafSystem):
    """Source of section VI's desired trajectory and its derivatives.

    .. pydrake_system::

        name: DesiredTrajectory
        output_ports:
        - desired_state
        - desired_acceleration

    ``desired_state`` is ``[q_d, q_d']`` and ``desired_acceleration`` is ``q_d''`` (radians).
    ``derivative(t, k)`` gives ``q_d^(k)`` for k = 0..4 in closed form, the derivatives that
    Assumption 2 requires to exist and be bounded.

    Args:
        params: ``TrajectoryParams``; their length sets n.
    """

    MAX_ORDER = 4

    def __init__(self, params: TrajectoryParams | None = None):
        LeafSystem.__init__(self)
        self._params = params or TrajectoryParams()
        a = self._params.arrays()
        self._offset = np.radians(a["offset_deg"])
        self._amplitude = np.radians(a["amplitude_deg"])
        self._omega = a["frequency_rad_s"]
        self._ramp = a["ramp_per_s3"]
        self._per_joint = [tuple(map(float, row)) for row in
                           zip(self._offset, self._amplitude, self._omega, self._ramp)]
        n = self._params.num_joints
        self._n = n
        self._state = self.DeclareVectorOutputPort(
            "desired_state", 2 * n, self._CalcState, prerequisites_of_calc={self.time_ticket()})
        self._acceleration = self.DeclareVectorOutputPort(
            "desired_acceleration", n, self._CalcAcceleration,
            prerequisites_of_calc={self.time_ticket()})

    @property
    def params(self) -> TrajectoryParams:
        return self._params

    @property
    def num_joints(self) -> int:
        return self._n

    def get_desired_state_output_port(self):
        return self._state

    def get_desired_acceleration_output_port(self):
        return self._acceleration

    def derivatives(self, t: float, max_order: int = MAX_ORDER) -> np.ndarray:
        """Rows k = 0..max_order of ``q_d^(k)(t)`` [rad/s^k], shape (max_order+1, n).

        With ``f = offset + amplitude sin(w t)`` and ``g = 1 - h``, ``h = exp(p)``,
        ``p = -c t^3``, Leibniz's rule gives ``q_d^(k) = sum_j C(k, j) f^(j) g^(k-j)``.
        """
        if not 0 <= max_order <= self.MAX_ORDER:
            raise ValueError(f"max_order must be within 0..{self.MAX_ORDER}; got {max_order}")
        c, w = self._ramp, self._omega
        f = [self._offset + self._amplitude * np.sin(w * t)]
        for k in range(1, max_order + 1):
            f.append(self._amplitude * w ** k * np.sin(w * t + k * np.pi / 2))
        h = np.exp(-c * t ** 3)
        p1, p2, p3 = -3 * c * t ** 2, -6 * c * t, -6 * c
        h_k = [h, p1 * h, (p2 + p1 ** 2) * h, (p3 + 3 * p1 * p2 + p1 ** 3) * h,
               (3 * p2 ** 2 + 4 * p1 * p3 + 6 * p1 ** 2 * p2 + p1 ** 4) * h]
        g = [1.0 - h] + [-hk for hk in h_k[1:]]
        out = np.zeros((max_order + 1, self._n))
        for k in range(max_order + 1):
            out[k] = sum(comb(k, j) * f[j] * g[k - j] for j in range(k + 1))
        return out

    def derivative_bounds(self, horizon_s: float, step_s: float = 1e-3,
                          margin: float = 0.01) -> np.ndarray:
        """``sup |q_d^(k)|`` over ``[0, horizon_s]`` for k = 0..4, shape (5, n).

        Sampled every ``step_s`` and enlarged by ``margin`` (relative): the trajectory is a
        smooth ramp into a sinusoid, so a 1 ms grid misses its peaks by far less than 1%.
        """
        times = np.arange(0.0, horizon_s + step_s, step_s)
        peaks = np.max(np.abs([self.derivatives(t) for t in times]), axis=0)
        return (1.0 + margin) * peaks

    def state(self, t: float) -> np.ndarray:
        """``[q_d(t), q_d'(t)]``: rows 0 and 1 of ``derivatives`` written out per joint in
        scalar arithmetic, since this is evaluated at every distinct time the integrator
        visits (a quarter of the cost of the array form for a few joints)."""
        q, qd = [], []
        for offset, amplitude, omega, ramp in self._per_joint:
            phase = omega * t
            h = math.exp(-ramp * t * t * t)
            f0 = offset + amplitude * math.sin(phase)
            q.append(f0 * (1.0 - h))
            qd.append(amplitude * omega * math.cos(phase) * (1.0 - h) + f0 * 3.0 * ramp * t * t * h)
        return np.array(q + qd)

    def _CalcState(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.state(context.get_time()))

    def _CalcAcceleration(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.derivatives(context.get_time(), 2)[2])
