"""Sensors of the hardware loop: encoders, noise, velocity estimation (the authors' real-time
program: 614,400 counts per revolution, backward difference through a second-order low-pass;
docs/hardware.md).

Each is a small Drake system on a state-shaped signal ``[q, q']`` (size 2n), so they chain:
plant state -> ``PositionNoise`` -> ``EncoderQuantizer`` -> ``BackwardDifferenceVelocity``
-> the controllers' ``estimated_state``. Noise and quantization act on positions only; the
velocity estimator replaces ``q'`` by its estimate from the measured positions.
"""

import numpy as np
from pydrake import symbolic
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    EventStatus,
    LeafSystem_,
    State,
)
from pydrake.systems.primitives import Adder, Demultiplexer, LinearSystem, MatrixGain, Multiplexer
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.systems.expressions import expression_system
from satrise_drake.systems.per_joint import check_num_joints, describe
from satrise_drake.systems.scalars import SCALARS


class _StateSignal:
    """The port getters of a sensor on the state-shaped signal ``[q, q']``."""

    def get_state_input_port(self):
        return self.GetInputPort("state")

    def get_state_output_port(self):
        return self.GetOutputPort("state")


def check_counts(counts_per_revolution, num_joints: int) -> np.ndarray:
    """Encoder counts per revolution, one per joint (a number is every joint's).

    Raises:
        ValueError: unless whole numbers >= 1.
    """
    counts = np.broadcast_to(np.asarray(counts_per_revolution, dtype=float), (num_joints,))
    if not np.all(np.isfinite(counts)) or np.any(counts < 1) or np.any(counts != np.round(counts)):
        raise ValueError("encoder counts_per_revolution must be whole numbers >= 1; got "
                         f"{describe(counts_per_revolution)}")
    return counts.copy()


def check_noise(std_rad, num_joints: int, seed) -> np.ndarray:
    """The noise's standard deviation per joint (a number is every joint's).

    Raises:
        ValueError: unless finite and >= 0, with a non-negative whole seed.
    """
    std = np.broadcast_to(np.asarray(std_rad, dtype=float), (num_joints,))
    if not np.all(np.isfinite(std)) or np.any(std < 0):
        raise ValueError(f"position noise std must be finite and >= 0; got {describe(std_rad)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"noise seed must be a non-negative integer; got {describe(seed)}")
    return std.copy()


class EncoderQuantizer(_StateSignal, Diagram):
    """Rounds positions to whole encoder counts: ``q_m = round(q / d) d``, ``d = 2 pi / N``.

    .. pydrake_system::

        name: EncoderQuantizer
        input_ports:
        - state
        output_ports:
        - state

    Drake evaluates the rounding, ``floor(q / d + 1/2) d``, in C++ (``expression_system``).

    Args:
        num_joints: n.
        counts_per_revolution: N per joint (614,400 on the paper's testbed).
    """

    def __init__(self, num_joints: int, counts_per_revolution):
        Diagram.__init__(self)
        n = check_num_joints(num_joints)
        counts = check_counts(counts_per_revolution, n)
        self._step = 2 * np.pi / counts
        x = MakeVectorVariable(2 * n, "x")
        rounded = [symbolic.floor(x[i] / float(self._step[i]) + 0.5) * float(self._step[i])
                   for i in range(n)]
        builder = DiagramBuilder()
        expression = builder.AddSystem(expression_system(
            outputs=rounded + list(x[n:]), inputs=x, name="encoder_counts"))
        builder.ExportInput(expression.get_input_port(), "state")
        builder.ExportOutput(expression.get_output_port(), "state")
        builder.BuildInto(self)

    @property
    def resolution(self) -> np.ndarray:
        """One count [rad], per joint."""
        return self._step.copy()


class PositionNoise(_StateSignal, Diagram):
    """Adds zero-mean Gaussian noise to the positions, a new draw every ``period``.

    .. pydrake_system::

        name: PositionNoise
        input_ports:
        - state
        output_ports:
        - state

    The draw of sample ``k = floor(t / period)`` is a pure function of ``(seed, k)``, so the
    system keeps no random state and a run is reproducible: the draws come in blocks of
    ``BLOCK`` samples, block ``b`` from numpy's generator seeded with ``(seed, b)``. The noise
    is a source of time alone (one Python call per sample); Drake adds it to the state in
    C++.

    Args:
        num_joints: n.
        std_rad: standard deviation per joint [rad].
        period: time between draws [s].
        seed: any non-negative integer.
    """

    BLOCK = 4096

    def __init__(self, num_joints: int, std_rad, period: float, seed: int = 0):
        Diagram.__init__(self)
        n = check_num_joints(num_joints)
        std = check_noise(std_rad, n, seed)
        if not period > 0:
            raise ValueError(f"position noise period must be positive; got {period}")
        self._noise = _NoiseSource(std, float(period), int(seed))
        builder = DiagramBuilder()
        builder.AddSystem(self._noise)
        total = builder.AddSystem(Adder(2, 2 * n))
        builder.ExportInput(total.get_input_port(0), "state")
        builder.Connect(self._noise.get_output_port(), total.get_input_port(1))
        builder.ExportOutput(total.get_output_port(), "state")
        builder.BuildInto(self)

    def draw(self, t: float) -> np.ndarray:
        """The noise added at time t (constant over each period)."""
        return self._noise.draw(t)


@TemplateSystem.define("_NoiseSource_", T_list=SCALARS)
def _NoiseSource_(T):
    class _NoiseSource(LeafSystem_[T]):
        """``[std * w_k, 0]`` with ``w_k`` standard normal, ``k = floor(t / period)``."""

        def _construct(self, std: np.ndarray, period: float, seed: int, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._std, self._period, self._seed = std, period, seed
            self._n = std.size
            # The last block of draws: a memo of the pure function (seed, k) -> w_k, not state.
            self._block_index, self._block = -1, None
            self.DeclareVectorOutputPort("noise", 2 * self._n, self._CalcNoise,
                                         prerequisites_of_calc={self.time_ticket()})

        def _construct_copy(self, other, converter=None):
            _NoiseSource._construct(self, other._std, other._period, other._seed,
                                    converter=converter)

        def draw(self, t: float) -> np.ndarray:
            k = int(np.floor(t / self._period + 1e-9))
            block, offset = divmod(k, PositionNoise.BLOCK)
            if block != self._block_index:
                self._block = self._std * np.random.default_rng(
                    [self._seed, block]).standard_normal((PositionNoise.BLOCK, self._n))
                self._block_index = block
            return self._block[offset].copy()

        def _CalcNoise(self, context: Context, output: BasicVector) -> None:
            t = context.get_time()
            if T is not float:
                t = t.value()  # the draw is a function of the time's value only
            output.SetFromVector(np.concatenate([self.draw(t), np.zeros(self._n)]))

    return _NoiseSource


_NoiseSource = _NoiseSource_[None]


def butterworth_coefficients(cutoff_hz: float, damping: float, period: float):
    """``(b, a)`` of ``w^2 / (s^2 + 2 zeta w s + w^2)`` by the bilinear transform, with the
    cut-off prewarped; ``a[0] = 1``. ``zeta = 1/sqrt(2)`` is the Butterworth filter."""
    if not (cutoff_hz > 0 and np.isfinite(cutoff_hz)):
        raise ValueError(f"velocity filter cutoff must be positive; got {cutoff_hz}")
    if not (damping > 0 and np.isfinite(damping)):
        raise ValueError(f"velocity filter damping must be positive; got {damping}")
    if cutoff_hz >= 0.5 / period:
        raise ValueError(f"velocity filter cutoff {cutoff_hz} Hz must be below the Nyquist "
                         f"frequency {0.5 / period:g} Hz")
    w = 2.0 / period * np.tan(np.pi * cutoff_hz * period)  # prewarped [rad/s]
    k = 2.0 / period
    a0 = k * k + 2 * damping * w * k + w * w
    b = np.array([w * w, 2 * w * w, w * w]) / a0
    a = np.array([1.0, (2 * w * w - 2 * k * k) / a0, (k * k - 2 * damping * w * k + w * w) / a0])
    return b, a


def biquad_state_space(b, a):
    """``(A, B, C, D)`` of the biquad ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``
    (transposed direct form II: ``y_k = b0 u_k + s1_k``, ``s1_{k+1} = (b1 - a1 b0) u_k - a1
    s1_k + s2_k``, ``s2_{k+1} = (b2 - a2 b0) u_k - a2 s1_k``; zero state is rest)."""
    return (np.array([[-a[1], 1.0], [-a[2], 0.0]]),
            np.array([[b[1] - a[1] * b[0]], [b[2] - a[2] * b[0]]]),
            np.array([[1.0, 0.0]]), np.array([[b[0]]]))


class BackwardDifferenceVelocity(_StateSignal, Diagram):
    """Velocity from sampled positions: ``(q_k - q_{k-1}) / T``, optionally low-passed.

    .. pydrake_system::

        name: BackwardDifferenceVelocity
        input_ports:
        - state
        output_ports:
        - state

    The output is ``[q, v_hat]``: the input's positions and the estimate. The estimate at
    sample ``k`` uses the positions read at ``t_k`` (direct feedthrough) and those stored at
    ``t_{k-1}``, so a controller sampled at the same instants sees no extra delay; the
    second-order low-pass ``w^2 / (s^2 + 2 zeta w s + w^2)`` (bilinear transform, as a
    discrete Drake ``LinearSystem`` of period T) is optional. The stored positions start at
    the first reading (no spurious velocity at t = 0) and change only at the samples; the
    output is meant to be read there (by controllers sampled at the same period). The
    difference and the filter are Drake systems in C++; only storing the reading is Python.

    Args:
        num_joints: n.
        period: T [s].
        cutoff_hz: the filter's cut-off; 0 or None for no filter.
        damping: the filter's zeta (0.7071 for Butterworth).
    """

    def __init__(self, num_joints: int, period: float, cutoff_hz: float | None = None,
                 damping: float = 1 / np.sqrt(2)):
        Diagram.__init__(self)
        if not (period > 0 and np.isfinite(period)):
            raise ValueError(f"velocity estimator period must be positive; got {period}")
        n = check_num_joints(num_joints)
        self._filtered = bool(cutoff_hz)
        builder = DiagramBuilder()
        split = builder.AddSystem(Demultiplexer([n, n]))
        builder.ExportInput(split.get_input_port(), "state")
        positions = split.get_output_port(0)
        memory = builder.AddSystem(_LastSample(n, float(period)))
        builder.Connect(positions, memory.get_input_port())
        pair = builder.AddSystem(Multiplexer([n, n]))
        builder.Connect(positions, pair.get_input_port(0))
        builder.Connect(memory.get_output_port(), pair.get_input_port(1))
        identity = np.eye(n) / period
        difference = builder.AddSystem(MatrixGain(np.hstack([identity, -identity])))
        builder.Connect(pair.get_output_port(), difference.get_input_port())
        estimate = difference.get_output_port()
        if self._filtered:
            b, a = butterworth_coefficients(cutoff_hz, damping, period)
            blocks = biquad_state_space(b, a)
            matrices = [np.kron(np.eye(n), block) for block in blocks]
            low_pass = builder.AddSystem(LinearSystem(*matrices, time_period=period))
            builder.Connect(estimate, low_pass.get_input_port())
            estimate = low_pass.get_output_port()
        out = builder.AddSystem(Multiplexer([n, n]))
        builder.Connect(positions, out.get_input_port(0))
        builder.Connect(estimate, out.get_input_port(1))
        builder.ExportOutput(out.get_output_port(), "state")
        builder.BuildInto(self)


@TemplateSystem.define("_LastSample_", T_list=SCALARS)
def _LastSample_(T):
    class _LastSample(LeafSystem_[T]):
        """The input as read at the last sample ``t_k = k T``: ``q_{k-1}`` until the update
        at ``t_k`` (which the other systems sampled at ``t_k`` read before it), starting at
        the first reading."""

        def _construct(self, size: int, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._size, self._period = size, period
            self._input = self.DeclareVectorInputPort("value", size)
            self._stored = self.DeclareDiscreteState(size)
            self.DeclareInitializationDiscreteUpdateEvent(self._Store)
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Store)
            self.DeclareStateOutputPort("last_sample", self._stored)

        def _construct_copy(self, other, converter=None):
            _LastSample._construct(self, other._size, other._period, converter=converter)

        def _Store(self, context, discrete_state) -> EventStatus:
            discrete_state.get_mutable_vector(self._stored).SetFromVector(
                self._input.Eval(context))
            return EventStatus.Succeeded()

    return _LastSample


_LastSample = _LastSample_[None]


class _PositionFreeze(_StateSignal):
    """A sensor fault: the positions stay at their last value during ``[start, start + D)``.

    .. pydrake_system::

        name: PositionFreeze
        input_ports:
        - state
        output_ports:
        - state

    The last good reading is stored every ``period`` (the control period, or 1 ms for a
    continuous loop) while the fault is off; during the fault the output's positions are that
    reading (velocities pass through: an exact velocity sensor is not at fault; a
    backward-difference estimate downstream sees zero motion).

    Args:
        num_joints: n.
        start_s, duration_s: the fault's interval.
        period: how often the last good reading is stored [s].
    """

    def _construct(self, num_joints: int, start_s: float, duration_s: float, period: float,
                   converter=None):
        LeafSystem_[self._scalar].__init__(self, converter)
        num_joints = check_num_joints(num_joints)
        self._arguments = (num_joints, start_s, duration_s, period)
        if not (np.isfinite(start_s) and start_s >= 0 and duration_s > 0 and period > 0):
            raise ValueError("sensor fault needs start_s >= 0, duration_s > 0 and period > 0")
        self._n = num_joints
        self._start, self._end = float(start_s), float(start_s + duration_s)
        self._input = self.DeclareVectorInputPort("state", 2 * num_joints)
        self._last = self.DeclareDiscreteState(np.zeros(num_joints))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Store)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._Store)
        self.DeclareVectorOutputPort("state", 2 * num_joints, self._CalcOutput)

    def faulty(self, t) -> bool:
        return self._start <= t < self._end

    def _Store(self, context: Context, state: State) -> EventStatus:
        if not self.faulty(context.get_time()):
            state.get_mutable_discrete_state(self._last).SetFromVector(
                self._input.Eval(context)[: self._n])
        return EventStatus.Succeeded()

    def _CalcOutput(self, context: Context, output: BasicVector) -> None:
        x = self._input.Eval(context).copy()
        if self.faulty(context.get_time()):
            x[: self._n] = context.get_discrete_state(self._last).CopyToVector()
        output.SetFromVector(x)


@TemplateSystem.define("PositionFreeze_", T_list=SCALARS)
def PositionFreeze_(T):
    """``PositionFreeze`` for the scalar type ``T`` of ``SCALARS``."""

    class PositionFreeze(_PositionFreeze, LeafSystem_[T]):
        __doc__ = _PositionFreeze.__doc__
        _scalar = T
        _construct = _PositionFreeze._construct

        def _construct_copy(self, other, converter=None):
            _PositionFreeze._construct(self, *other._arguments, converter=converter)

    return PositionFreeze


PositionFreeze = PositionFreeze_[None]
