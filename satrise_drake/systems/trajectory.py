"""The desired trajectory: section VI's ramped sinusoid with analytic derivatives
(Assumption 2), or a smooth spline through a user's waypoints, each about a home pose."""

import dataclasses
from dataclasses import dataclass, field
from math import comb

import numpy as np
from pydrake import symbolic
from pydrake.symbolic import Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from satrise_drake.systems.expressions import expression_system
from satrise_drake.systems.per_joint import describe, per_joint_arrays

TRAJECTORY_FIELDS = ("offset_deg", "amplitude_deg", "frequency_rad_s", "ramp_per_s3")
# A waypoint trajectory holds its last point for this long after it [s] (beyond any run).
HOLD_S = 1.0e6
# Waypoint times lie within [0, HOLD_S] and at least this far apart [s] (Drake's spline
# refuses times closer than the doubles can tell apart, and ends the process on a time of
# 1e300); every angle of the trajectory within +-MAX_ANGLE_DEG, every rate within MAX_RATE.
MIN_WAYPOINT_SPACING_S = 1e-6
MAX_ANGLE_DEG = 1e6
MAX_RATE = 1e6


@dataclass
class TrajectoryParams:
    """The desired trajectory ``q_d(t) = home + shape(t)``, angles in degrees.

    The shape is section VI's ``(offset_i + amplitude_i sin(frequency_i t)) (1 - exp(-ramp_i
    t^3))`` (the defaults: the paper's ``q_d1 = q_d2 = (45 + 60 sin 2t)(1 - exp(-0.01 t^3))``
    deg), or, when waypoints are given, Drake's cubic spline with continuous second
    derivatives through them (``PiecewisePolynomial.CubicWithContinuousSecondDerivatives``),
    at rest at the first and the last, held at the last after it; the sinusoid's fields are
    then not used.
    """

    # Constant part [deg].
    offset_deg: list[float] = field(default_factory=lambda: [45.0, 45.0])
    # Amplitude of the sine [deg].
    amplitude_deg: list[float] = field(default_factory=lambda: [60.0, 60.0])
    # Angular frequency of the sine [rad/s].
    frequency_rad_s: list[float] = field(default_factory=lambda: [2.0, 2.0])
    # Rate c of the start-up ramp 1 - exp(-c t^3) [1/s^3]; 0 means no motion.
    ramp_per_s3: list[float] = field(default_factory=lambda: [0.01, 0.01])
    # The pose the shape is added to [deg]; empty: zero (section VI).
    home_deg: list[float] = field(default_factory=list)
    # Waypoints: increasing times from 0 [s], and per time one position per joint [deg]
    # (offsets from home); empty: the sinusoid.
    waypoint_times_s: list[float] = field(default_factory=list)
    waypoint_positions_deg: list[list[float]] = field(default_factory=list)

    @classmethod
    def hold(cls) -> "TrajectoryParams":
        """No motion given: every per-joint field of the sinusoid empty, on any number of
        joints (see ``arrays``: ``q_d = home``, or a sine where ``amplitude_deg`` is given)."""
        return cls(offset_deg=[], amplitude_deg=[], frequency_rad_s=[], ramp_per_s3=[])

    @property
    def uses_waypoints(self) -> bool:
        return bool(self.waypoint_times_s or self.waypoint_positions_deg)

    @property
    def num_joints(self) -> int:
        """The joints the fields are given for (the longest field; 0: none given)."""
        if self.uses_waypoints:
            return int(np.shape(self.waypoint_positions_deg)[-1]) \
                if np.ndim(self.waypoint_positions_deg) == 2 else 0
        return max(int(np.size(getattr(self, name))) for name in TRAJECTORY_FIELDS + ("home_deg",))

    def for_joints(self, num_joints: int) -> "TrajectoryParams":
        """A copy with the sinusoid's fields resolved for ``num_joints`` joints (``arrays``;
        an empty ``home_deg`` stays empty: zero on any arm).

        Raises:
            ValueError: as ``arrays``.
        """
        a = self.arrays(num_joints)
        if self.uses_waypoints:
            return dataclasses.replace(self)
        return dataclasses.replace(self, **{name: a[name].tolist() for name in TRAJECTORY_FIELDS})

    def arrays(self, num_joints: int | None = None) -> dict[str, np.ndarray]:
        """The validated fields as arrays for ``num_joints`` joints: the sinusoid's
        (``TRAJECTORY_FIELDS``) or ``times_s`` and ``positions_deg`` (rows per time), and
        ``home_deg``. A field of the sinusoid left empty follows the joint count: the
        offset and the amplitude zero (no motion), the frequency and the ramp needed only
        where an amplitude (or an offset) is given.

        Raises:
            ValueError: one line naming the field.
        """
        n = self.num_joints if num_joints is None else num_joints
        if self.uses_waypoints:
            out = _waypoint_arrays(self.waypoint_times_s, self.waypoint_positions_deg, n)
        else:
            given = [name for name in TRAJECTORY_FIELDS if np.size(getattr(self, name))]
            out = per_joint_arrays("trajectory", self, given, n)
            for name in ("offset_deg", "amplitude_deg"):
                out.setdefault(name, np.zeros(n))
            for name, needs in (("frequency_rad_s", ("amplitude_deg",)),
                                ("ramp_per_s3", ("amplitude_deg", "offset_deg"))):
                if name not in out:
                    used = [field for field in needs if np.any(out[field])]
                    if used:
                        raise ValueError(f"trajectory '{name}' must be given with "
                                         f"'{used[0]}' (one per joint)")
                    out[name] = np.zeros(n)
            if np.any(out["ramp_per_s3"] < 0):
                raise ValueError("trajectory 'ramp_per_s3' must be >= 0")
            for name, bound in (("offset_deg", MAX_ANGLE_DEG), ("amplitude_deg", MAX_ANGLE_DEG),
                                ("frequency_rad_s", MAX_RATE), ("ramp_per_s3", MAX_RATE)):
                if np.max(np.abs(out[name])) > bound:
                    raise ValueError(f"trajectory '{name}' must be within +-{bound:g}; got "
                                     f"{describe(getattr(self, name))}")
        if self.home_deg:
            out.update(per_joint_arrays("trajectory", self, ("home_deg",), n))
            if np.max(np.abs(out["home_deg"])) > MAX_ANGLE_DEG:
                raise ValueError(f"trajectory 'home_deg' must be within +-{MAX_ANGLE_DEG:g}; "
                                 f"got {describe(self.home_deg)}")
        else:
            out["home_deg"] = np.zeros(n)
        return out


def _waypoint_arrays(times, positions, n: int) -> dict[str, np.ndarray]:
    try:
        t = np.asarray(times, dtype=float)
        q = np.asarray(positions, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("trajectory waypoints must be numbers: 'waypoint_times_s' a list, "
                         "'waypoint_positions_deg' a list of rows") from None
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"trajectory 'waypoint_times_s' must list at least 2 times; got "
                         f"{describe(times)}")
    if q.shape != (t.size, n):
        raise ValueError(f"trajectory 'waypoint_positions_deg' must have one row of {n} "
                         f"positions (one per joint) per waypoint time ({t.size}); got shape "
                         f"{q.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise ValueError("trajectory waypoints must be finite")
    if t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise ValueError(f"trajectory 'waypoint_times_s' must start at 0 and increase; got "
                         f"{describe(times)}")
    if t[-1] > HOLD_S:
        raise ValueError(f"trajectory 'waypoint_times_s' must end by {HOLD_S:g} s; got "
                         f"{t[-1]:g} s")
    if np.min(np.diff(t)) < MIN_WAYPOINT_SPACING_S:
        k = int(np.argmin(np.diff(t)))
        raise ValueError(f"trajectory 'waypoint_times_s' must be at least "
                         f"{MIN_WAYPOINT_SPACING_S:g} s apart; waypoints {k} and {k + 1} are "
                         f"{t[k + 1] - t[k]:.3g} s apart")
    if np.max(np.abs(q)) > MAX_ANGLE_DEG:
        raise ValueError(f"trajectory 'waypoint_positions_deg' must be within "
                         f"+-{MAX_ANGLE_DEG:g} deg; got {np.max(np.abs(q)):.3g}")
    return {"times_s": t, "positions_deg": q}


def _closed_form(t, offset, amplitude, omega, ramp, sin, cos, exp):
    """``(q_d, q_d', q_d'')`` of one joint's shape, factored: with ``f = offset + amplitude
    sin(w t)`` and ``g = 1 - h``, ``h = exp(-c t^3)``, ``q_d^(k) = sum_j C(k, j) f^(j)
    g^(k-j)``, where ``g' = 3 c t^2 h`` and ``g'' = (6 c t - 9 c^2 t^4) h``. Each of sin, cos
    and exp appears once per term (Drake's expressions are evaluated as written, without
    shared terms)."""
    phase = omega * t
    h = exp(-ramp * (t * t * t))
    f0 = offset + amplitude * sin(phase)
    f1 = amplitude * omega * cos(phase)
    f2 = -amplitude * omega * omega * sin(phase)
    g0 = 1.0 - h
    g1 = 3.0 * ramp * (t * t) * h
    g2 = (6.0 * ramp * t - 9.0 * ramp * ramp * (t * t * t * t)) * h
    return f0 * g0, f1 * g0 + f0 * g1, f2 * g0 + 2.0 * f1 * g1 + f0 * g2


def waypoint_polynomial(times_s, positions_rad) -> PiecewisePolynomial:
    """The C2 cubic spline through ``positions_rad`` (rows per time) at ``times_s``, at rest
    at both ends, then held at the last point for ``HOLD_S``."""
    times = np.asarray(times_s, dtype=float)
    samples = np.asarray(positions_rad, dtype=float).T
    n = samples.shape[0]
    spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, samples, np.zeros(n), np.zeros(n))
    last = samples[:, -1:]
    spline.ConcatenateInTime(PiecewisePolynomial.ZeroOrderHold(
        [times[-1], times[-1] + HOLD_S], np.hstack([last, last])))
    return spline


class DesiredTrajectory(Diagram):
    """Source of the desired trajectory and its derivatives (``TrajectoryParams``).

    .. pydrake_system::

        name: DesiredTrajectory
        output_ports:
        - desired_state
        - desired_acceleration

    ``desired_state`` is ``[q_d, q_d']`` and ``desired_acceleration`` is ``q_d''`` (radians),
    evaluated by Drake in C++: closed-form expressions of time for the sinusoid
    (``expression_system``), ``TrajectorySource`` systems for waypoints. ``derivatives(t,
    max_order)`` gives ``q_d^(k)`` for k = 0..4, the derivatives that Assumption 2 requires
    to exist and be bounded: in closed form for the sinusoid; for waypoints the spline's,
    whose third derivative steps at the waypoints and whose fourth is zero between them
    (``smooth_order`` is 2: Assumption 2 holds only piecewise).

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
        self._home = np.radians(a["home_deg"])
        n = self._home.size
        self._n = n
        builder = DiagramBuilder()
        if self._params.uses_waypoints:
            self._polynomial = waypoint_polynomial(
                a["times_s"], self._home + np.radians(a["positions_deg"]))
            self._derivative_polynomials = [self._polynomial] + [
                self._polynomial.derivative(k) for k in range(1, self.MAX_ORDER)]
            state = builder.AddSystem(TrajectorySource(self._polynomial, 1))
            acceleration = builder.AddSystem(TrajectorySource(self._derivative_polynomials[2]))
            state.set_name("desired_state")
            acceleration.set_name("desired_acceleration")
        else:
            self._polynomial = None
            self._offset = np.radians(a["offset_deg"])
            self._amplitude = np.radians(a["amplitude_deg"])
            self._omega = a["frequency_rad_s"]
            self._ramp = a["ramp_per_s3"]
            t = Variable("t")
            terms = [_closed_form(t, *map(float, row), symbolic.sin, symbolic.cos, symbolic.exp)
                     for row in zip(self._offset, self._amplitude, self._omega, self._ramp)]
            state = builder.AddSystem(expression_system(
                time=t, outputs=[home + q for home, (q, _, _) in zip(self._home, terms)]
                + [qd for _, qd, _ in terms], name="desired_state"))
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

    @property
    def smooth_order(self) -> int:
        """The highest derivative continuous everywhere: 4 (and beyond) for the sinusoid, 2
        for a waypoint spline."""
        return 2 if self._polynomial is not None else self.MAX_ORDER

    @property
    def end_time_s(self) -> float:
        """When a waypoint trajectory comes to rest at its last point (inf: a sinusoid)."""
        return float(self._polynomial.get_segment_times()[-2]) if self._polynomial is not None \
            else np.inf

    def get_desired_state_output_port(self):
        return self.get_output_port(0)

    def get_desired_acceleration_output_port(self):
        return self.get_output_port(1)

    def derivatives(self, t: float, max_order: int = MAX_ORDER) -> np.ndarray:
        """Rows k = 0..max_order of ``q_d^(k)(t)`` [rad/s^k], shape (max_order+1, n)."""
        return self.derivatives_at(np.array([float(t)]), max_order)[0]

    def derivatives_at(self, times, max_order: int = MAX_ORDER) -> np.ndarray:
        """``q_d^(k)`` at each of ``times`` for k = 0..max_order, shape (len(times),
        max_order+1, n).

        For the sinusoid, with ``f = offset + amplitude sin(w t)`` and ``g = 1 - h``,
        ``h = exp(p)``, ``p = -c t^3``, Leibniz's rule gives ``q_d^(k) = sum_j C(k, j) f^(j)
        g^(k-j)``; for waypoints, the spline's derivatives (the fourth zero a.e.).
        """
        if not (isinstance(max_order, (int, np.integer)) and 0 <= max_order <= self.MAX_ORDER):
            raise ValueError(f"max_order must be within 0..{self.MAX_ORDER}; got {max_order}")
        t = np.asarray(times, dtype=float).reshape(-1)
        out = np.zeros((t.size, max_order + 1, self._n))
        if self._polynomial is not None:
            for k in range(min(max_order, self.MAX_ORDER - 1) + 1):
                out[:, k, :] = self._derivative_polynomials[k].vector_values(t).T
            return out
        c, w = self._ramp, self._omega
        tt = t[:, None]
        f = [self._offset + self._amplitude * np.sin(w * tt)]
        for k in range(1, max_order + 1):
            f.append(self._amplitude * w ** k * np.sin(w * tt + k * np.pi / 2))
        h = np.exp(-c * tt ** 3)
        p1, p2, p3 = -3 * c * tt ** 2, -6 * c * tt, -6 * c
        h_k = [h, p1 * h, (p2 + p1 ** 2) * h, (p3 + 3 * p1 * p2 + p1 ** 3) * h,
               (3 * p2 ** 2 + 4 * p1 * p3 + 6 * p1 ** 2 * p2 + p1 ** 4) * h]
        g = [1.0 - h] + [-hk for hk in h_k[1:]]
        for k in range(max_order + 1):
            out[:, k, :] = sum(comb(k, j) * f[j] * g[k - j] for j in range(k + 1))
        out[:, 0, :] += self._home
        return out

    def derivative_bounds(self, horizon_s: float, step_s: float = 1e-3,
                          margin: float = 0.01) -> np.ndarray:
        """``sup |q_d^(k)|`` over ``[0, horizon_s]`` for k = 0..4, shape (5, n).

        Sampled every ``step_s`` and enlarged by ``margin`` (relative): the sinusoid is a
        smooth ramp into a sine, so a 1 ms grid misses its peaks by far less than 1%; a
        spline's third derivative is constant between waypoints, so the grid finds it.
        """
        times = np.arange(0.0, horizon_s + step_s, step_s)
        peaks = np.max(np.abs(self.derivatives_at(times)), axis=0)
        return (1.0 + margin) * peaks

    def state(self, t: float) -> np.ndarray:
        """``[q_d(t), q_d'(t)]``, what ``desired_state`` outputs at ``t``."""
        return self.derivatives(t, 1).reshape(-1)


def first_limit_crossed(trajectory: DesiredTrajectory, horizon_s: float, lower, upper,
                        velocity, *, step_s: float = 1e-3, names=None) -> str:
    """A line naming the first joint, limit and time where ``trajectory`` over ``[0,
    horizon_s]`` (sampled every ``step_s``, and at the end) leaves the position limits
    ``[lower, upper]`` [rad] or exceeds the speed ``velocity`` [rad/s] (infinite: none);
    empty if it never does."""
    lower, upper, velocity = (np.asarray(x, dtype=float) for x in (lower, upper, velocity))
    if np.all(np.isinf(lower)) and np.all(np.isinf(upper)) and np.all(np.isinf(velocity)):
        return ""
    times = np.append(np.arange(0.0, horizon_s, step_s), horizon_s)
    d = trajectory.derivatives_at(times, 1)
    q, qd = d[:, 0, :], d[:, 1, :]
    names = list(names) if names is not None else [f"{i + 1}" for i in range(q.shape[1])]
    checks = (
        (q < lower, lambda i, k: f"its position {np.degrees(q[k, i]):.4g} deg is below the "
                                 f"lower limit {np.degrees(lower[i]):.4g} deg"),
        (q > upper, lambda i, k: f"its position {np.degrees(q[k, i]):.4g} deg is above the "
                                 f"upper limit {np.degrees(upper[i]):.4g} deg"),
        (np.abs(qd) > velocity, lambda i, k: f"its speed {np.degrees(abs(qd[k, i])):.4g} "
                                             f"deg/s exceeds the limit "
                                             f"{np.degrees(velocity[i]):.4g} deg/s"),
    )
    first = None
    for crossed, text in checks:
        hits = np.argwhere(crossed)
        if hits.size:
            k, i = hits[np.argmin(hits[:, 0])]
            if first is None or k < first[0]:
                first = (k, i, text)
    if first is None:
        return ""
    k, i, text = first
    return f"joint {names[i]!r} at t = {times[k]:.3f} s: {text(i, k)}"
