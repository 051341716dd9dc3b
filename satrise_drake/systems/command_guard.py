"""The robot side's guard on the torque commands it receives: what a driver applies, and when
it refuses."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, EventStatus, LeafSystem

# The guard's discrete state: the torque applied, the torque last commanded, then the scalars.
_SCALARS = ("last_utime", "last_arrival_s", "fresh", "stale", "held_off", "rejected",
            "clamped", "holding")


@dataclass(frozen=True)
class GuardCounts:
    """What a guard did, sample by sample (a sample is one control period)."""

    # Samples that applied the command answering the previous status.
    fresh: int
    # Samples that applied an older command (the answer to the previous status was late).
    stale: int
    # Samples with zero torque because no command had arrived for the hold-off time.
    held_off: int
    # Commands refused whole (a non-finite value, the wrong number of torques).
    rejected: int
    # Samples where a commanded torque above a limit was clamped to it.
    clamped: int


class CommandGuard(LeafSystem):
    """Applies the newest torque command, clamped to the actuator limits, once per period; zero
    torque when none came for ``hold_off_s``.

    .. pydrake_system::

        name: CommandGuard
        output_ports:
        - applied_torque
        - commanded_torque

    At each ``t_k = k period`` it calls ``receive()``, which returns the newest command
    received since the last call as ``(utime, torques)`` or None, and holds until ``t_{k+1}``:

    - a command with a non-finite value or not ``n`` torques is refused whole (never applied;
      the previous one stays, and the hold-off runs on);
    - the torques are clamped to ``[-limits, limits]``;
    - a command is *fresh* when it answers the status of ``t_{k-1}`` (its ``utime`` is that
      status's), else *stale* (an older answer is applied);
    - when no command has arrived for ``hold_off_s`` (or none yet), zero torque is applied
      and ``on_hold`` is called once with the time, until a command comes again.

    ``applied_torque`` is what the actuators get; ``commanded_torque`` the last command as
    received (before the clamp), for the status. The counts are in the Context (``counts``).
    """

    def __init__(self, num_joints: int, period_s: float, limits, hold_off_s: float,
                 receive: Callable[[], tuple[int, np.ndarray] | None],
                 on_hold: Callable[[float, bool], None] | None = None):
        LeafSystem.__init__(self)
        limits = np.asarray(limits, dtype=float)
        if limits.shape != (num_joints,) or not np.all(limits > 0):
            raise ValueError(f"the guard needs {num_joints} positive torque limits; got "
                             f"{limits.tolist()}")
        if not (math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"the control period must be positive; got {period_s}")
        if not (math.isfinite(hold_off_s) and hold_off_s >= period_s):
            raise ValueError(f"the hold-off must be at least one period ({period_s:g} s); got "
                             f"{hold_off_s}")
        self._n, self._period, self._limits = num_joints, float(period_s), limits
        self._hold_off, self._receive, self._on_hold = float(hold_off_s), receive, on_hold
        initial = np.zeros(2 * num_joints + len(_SCALARS))
        initial[2 * num_joints + _SCALARS.index("last_arrival_s")] = -math.inf
        self._state = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._Apply)
        self.DeclareVectorOutputPort("applied_torque", num_joints, self._CalcApplied,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("commanded_torque", num_joints, self._CalcCommanded,
                                     prerequisites_of_calc={self.xd_ticket()})

    def get_applied_torque_output_port(self):
        return self.get_output_port(0)

    def get_commanded_torque_output_port(self):
        return self.get_output_port(1)

    def _index(self, name: str) -> int:
        return 2 * self._n + _SCALARS.index(name)

    def counts(self, context: Context) -> GuardCounts:
        x = context.get_discrete_state(self._state).get_value()
        return GuardCounts(**{name: int(x[self._index(name)])
                              for name in ("fresh", "stale", "held_off", "rejected", "clamped")})

    def _Apply(self, context: Context, discrete: DiscreteValues) -> EventStatus:
        n = self._n
        x = context.get_discrete_state(self._state).get_value().copy()
        now = context.get_time()
        received = self._receive()
        if received is not None:
            utime, torques = received
            torques = np.asarray(torques, dtype=float)
            if torques.shape != (n,) or not np.all(np.isfinite(torques)):
                x[self._index("rejected")] += 1
            else:
                x[n: 2 * n] = torques
                x[self._index("last_utime")] = utime
                x[self._index("last_arrival_s")] = now
        holding = now - x[self._index("last_arrival_s")] >= self._hold_off - 1e-9
        if holding:
            x[:n] = 0.0
            x[self._index("held_off")] += 1
        else:
            commanded = x[n: 2 * n]
            clamped = np.clip(commanded, -self._limits, self._limits)
            if np.any(clamped != commanded):
                x[self._index("clamped")] += 1
            x[:n] = clamped
            answered = round((now - self._period) * 1e6)
            fresh = int(x[self._index("last_utime")]) >= answered
            x[self._index("fresh" if fresh else "stale")] += 1
        was_holding = bool(x[self._index("holding")])
        if holding != was_holding and self._on_hold is not None:
            self._on_hold(now, holding)
        x[self._index("holding")] = float(holding)
        discrete.get_mutable_vector(self._state).SetFromVector(x)
        return EventStatus.Succeeded()

    def _CalcApplied(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[: self._n])

    def _CalcCommanded(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(
            context.get_discrete_state(self._state).get_value()[self._n: 2 * self._n])
