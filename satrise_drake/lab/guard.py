"""The robot side's driver logic on the torque commands it receives: what it applies each
period, and when it refuses. A pure function of its inputs and Context: it reads no socket
and prints nothing (the run, ``lab.robot``, does both between ticks)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem, State


@dataclass(frozen=True)
class GuardCounts:
    """What a guard did, period by period."""

    # Periods that applied the command answering the previous status (a Panda command,
    # which does not say what it answers: a command that arrived during the last period).
    fresh: int = 0
    # Periods that applied an older command (the answer to the previous status was late).
    stale: int = 0
    # Periods of zero command (gravity compensation alone, where the driver has it): no
    # command for the hold-off time, or none yet.
    held_off: int = 0
    # Commands refused whole (a value that is not finite).
    rejected: int = 0
    # Periods where the torque (command plus gravity compensation) was clamped to a limit.
    clamped: int = 0


@dataclass(frozen=True)
class GuardState:
    """The guard's state (one abstract value in the Context)."""

    applied: tuple
    commanded: tuple
    # The accepted command's utime [us] (-1: none or not stamped) and when it came [s].
    command_utime: int = -1
    command_time_s: float = -math.inf
    # How many commands had passed the gate at the last period.
    commands_seen: int = 0
    # The previous period's time (its status's utime is what a fresh command answers).
    previous_tick_s: float = -math.inf
    holding: bool = True
    # The last command that came was refused (the run says "refusing commands").
    refusing: bool = False
    counts: GuardCounts = GuardCounts()

    def __deepcopy__(self, memo) -> GuardState:
        # Immutable (frozen, tuples of floats): Drake copies an abstract state's value when it
        # updates it (twice a period); a copy of an immutable value is the value itself, where
        # copy.deepcopy of the nested fields measured 100 us a period on the Panda.
        return self


def guard_step(state: GuardState, now: float, torque, command_utime: int | None,
               commands: int, gravity, limits: np.ndarray, hold_off_s: float) -> GuardState:
    """The guard's state after the period at ``now``: ``torque`` the newest command (its
    ``command_utime``, None where commands carry none), ``commands`` how many have passed
    the gate so far, ``gravity`` the driver's compensation at this period's pose (None:
    none), ``limits`` the actuators' limits.

    - a new command with a value that is not finite is refused whole (the previous one
      stays, and the hold-off runs on);
    - with no command for ``hold_off_s`` (or none yet) the command is zero;
    - the torque applied is ``clip(command + gravity, -limits, limits)``;
    - a command is fresh when it answers the previous period's status (its ``utime`` is that
      status's, the tick's microsecond ``round(t 1e6)``), or, unstamped, when it
      came during the last period; else stale.
    """
    commanded, utime, came = state.commanded, state.command_utime, state.command_time_s
    refusing, rejected = state.refusing, False
    new = commands > state.commands_seen
    if new:
        values = tuple(float(v) for v in torque)
        refusing = rejected = not all(map(math.isfinite, values))
        if not rejected:
            commanded, came = values, now
            utime = -1 if command_utime is None else int(command_utime)
    holding = now - came >= hold_off_s - 1e-9
    command = np.zeros(len(limits)) if holding else np.asarray(commanded, dtype=float)
    total = command if gravity is None else command + np.asarray(gravity, dtype=float)
    applied = np.clip(total, -limits, limits)
    if command_utime is not None and utime >= 0:
        fresh = utime == round(state.previous_tick_s * 1e6) if math.isfinite(
            state.previous_tick_s) else False
    else:
        fresh = new and came == now
    fresh = fresh and not holding
    old = state.counts
    counts = GuardCounts(fresh=old.fresh + fresh, stale=old.stale + (not holding and not fresh),
                         held_off=old.held_off + holding, rejected=old.rejected + rejected,
                         clamped=old.clamped + bool(np.any(applied != total)))
    return GuardState(applied=tuple(applied.tolist()), commanded=commanded,
                      command_utime=utime, command_time_s=came, commands_seen=commands,
                      previous_tick_s=now, holding=holding, refusing=refusing, counts=counts)


class CommandGuard(LeafSystem):
    """The driver's command logic, once per period (``guard_step``).

    .. pydrake_system::

        name: CommandGuard
        input_ports:
        - torque
        - time (optional)
        - commands
        - gravity (optional)
        output_ports:
        - applied_torque
        - commanded_torque

    ``torque`` and ``time`` are a command receiver's outputs (Drake's ``IiwaCommandReceiver``
    in torque-only mode: the newest command's torques and its utime in seconds), ``commands``
    how many commands have passed the gate (``lab.messages``), ``gravity`` the driver's
    gravity compensation (Drake's ``InverseDynamics`` in ``kGravityCompensation`` mode, as in
    ``SimIiwaDriver``). ``applied_torque`` is what the joints get, held over the period;
    ``commanded_torque`` the accepted command as received, for the status.
    """

    def __init__(self, num_joints: int, period_s: float, limits, hold_off_s: float):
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
        self._n, self._limits, self._hold_off = num_joints, limits, float(hold_off_s)
        zeros = (0.0,) * num_joints
        self._state = self.DeclareAbstractState(
            AbstractValue.Make(GuardState(applied=zeros, commanded=zeros)))
        self._torque = self.DeclareVectorInputPort("torque", num_joints)
        self._time = self.DeclareVectorInputPort("time", 1)
        self._commands = self.DeclareVectorInputPort("commands", 1)
        self._gravity = self.DeclareVectorInputPort("gravity", num_joints)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._Update)
        # The outputs are the state's: computed once a period, not at each derivative.
        ticket = self.abstract_state_ticket(self._state)
        self.DeclareVectorOutputPort("applied_torque", num_joints, self._CalcApplied,
                                     prerequisites_of_calc={ticket})
        self.DeclareVectorOutputPort("commanded_torque", num_joints, self._CalcCommanded,
                                     prerequisites_of_calc={ticket})

    def get_applied_torque_output_port(self):
        return self.GetOutputPort("applied_torque")

    def get_commanded_torque_output_port(self):
        return self.GetOutputPort("commanded_torque")

    def guard_state(self, context: Context) -> GuardState:
        return context.get_abstract_state(self._state).get_value()

    def counts(self, context: Context) -> GuardCounts:
        return self.guard_state(context).counts

    def _Update(self, context: Context, state: State) -> EventStatus:
        old = self.guard_state(context)
        commands = int(self._commands.Eval(context)[0])
        # The receiver's outputs are read only for a new command (before any, Drake's
        # receiver gives zeros).
        new = commands > old.commands_seen
        torque = self._torque.Eval(context) if new else old.commanded
        utime = None
        if self._time.HasValue(context):
            utime = round(float(self._time.Eval(context)[0]) * 1e6) if new else old.command_utime
        gravity = self._gravity.Eval(context) if self._gravity.HasValue(context) else None
        state.get_mutable_abstract_state(self._state).set_value(guard_step(
            old, context.get_time(), torque, utime, commands, gravity, self._limits,
            self._hold_off))
        return EventStatus.Succeeded()

    def _CalcApplied(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.guard_state(context).applied)

    def _CalcCommanded(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.guard_state(context).commanded)
