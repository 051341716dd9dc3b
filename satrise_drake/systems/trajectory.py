"""The desired trajectory of section VI with analytic derivatives (Assumption 2)."""

from dataclasses import dataclass, field
from math import comb

import numpy as np
from pydrake import symbolic
from pydrake.symbolic import Variable
from pydrake.systems.framework import Diagram, DiagramBuilder

from satrise_drake.systems.expressions import expression_system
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


def _closed_form(t, offset, amplitude, omega, ramp, sin, cos, exp):
    """``(q_d, q_d', q_d'')`` of one joint, factored: with ``f = offset + amplitude sin(w t)``
    and ``g = 1 - h``, ``h = exp(-c t^3)``, ``q_d^(k) = sum_j C(k, j) f^(j) g^(k-j)``, where
    ``g' = 3 c t^2 h`` and ``g'' = (6 c t - 9 c^2 t^4) h``. Each of sin, cos and exp appears
    once per term (Drake's expressions are evaluated as written, without shared terms)."""
    phase = omega * t
    h = exp(-ramp * (t * t * t))
    f0 = offset + amplitude * sin(phase)
    f1 = amplitude * omega * cos(phase)
    f2 = -amplitude * omega * omega * sin(phase)
    g0 = 1.0 - h
    g1 = 3.0 * ramp * (t * t) * h
    g2 = (6.0 * ramp * t - 9.0 * ramp * ramp * (t * t * t * t)) * h
    return f0 * g0, f1 * g0 + f0 * g1, f2 * g0 + 2.0 * f1 * g1 + f0 * g2


class DesiredTrajectory(Diagram):
    """Source of section VI's desired trajectory and its derivatives.

    .. pydrake_system::

        name: DesiredTrajectory
        output_ports:
        - desired_state
        - desired_acceleration

    ``desired_state`` is ``[q_d, q_d']`` and ``desired_acceleration`` is ``q_d''`` (radians),
    closed-form expressions of time that Drake evaluates in C++ (``expression_system``).
    ``derivative(t, k)`` gives ``q_d^(k)`` for k = 0..4 in closed form, the derivatives that
    Assumption 2 requires to exist and be bounded.

    Args:
        params: ``TrajectoryParams``; their length sets n.
    """

    MAX_ORDER = 4

    def __init__(self, params: TrajectoryParams | None = None):
        Diagram.__init__(self)
        if params is not None and not isinstance(params, TrajectoryParams):
            raise TypeError(f"params must be TrajectoryParams; got {type(params).__name__}")
        self._params = params or TrajectoryParams()
        a = self._params.arrays()
        self._offset = np.radians(a["offset_deg"])
        self._amplitude = np.radians(a["amplitude_deg"])
        self._omega = a["frequency_rad_s"]
        self._ramp = a["ramp_per_s3"]
        n = self._params.num_joints
        self._n = n
        t = Variable("t")
        terms = [_closed_form(t, *map(float, row), symbolic.sin, symbolic.cos, symbolic.exp)
                 for row in zip(self._offset, self._amplitude, self._omega, self._ramp)]
        builder = DiagramBuilder()
        state = builder.AddSystem(expression_system(
            time=t, outputs=[q for q, _, _ in terms] + [qd for _, qd, _ in terms],
            name="desired_state"))
        acceleration = builder.AddSystem(expression_system(
            time=t, outputs=[qdd for _, _, qdd in terms], name="desired_acceleration"))
        builder.ExportOutput(state.get_output_port(), "desired_state")
        builder.ExportOutput(acceleration.get_output_port(), "desired_acceleration")
        builder.BuildInto(self)

    @property
    def params(self) -> TrajectoryParams:
        return self._params

    @property
    def num_joints(self) -> int:
        return self._n

    def get_desired_state_output_port(self):
        return self.get_output_port(0)

    def get_desired_acceleration_output_port(self):
        return self.get_output_port(1)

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
        """``[q_d(t), q_d'(t)]``, what ``desired_state`` outputs at ``t``."""
        return self.derivatives(t, 1).reshape(-1)
