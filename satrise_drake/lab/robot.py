"""run_robot(scenario) -> RobotReport: the robot side (``lab.robot_side``) simulated in
wall-clock time behind its driver's messages, until its duration or an interrupt.

The run is a driver's loop, not Drake's real-time pacing: at each tick ``t_k`` of the wall
clock it publishes the status of ``t_k`` at once, takes the newest command through the gate
(``lab.messages``: a datagram that is not a command of the robot's size is refused and
counted), then simulates the period to ``t_{k+1}`` (the guard applying that command) and
waits for the next tick. Drake's pacing would publish each status at the end of the step
that reaches it, as late as that step took to compute (measured here: 6 % of the periods
between statuses above 1.1 ms, against 1.5 % for the tick). I/O happens here, between the
ticks, never inside a Drake event: the guard is a function of its inputs and Context.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator

from satrise_drake.assembly.driver import DEFAULT_LCM_URL
from satrise_drake.assembly.experiment import attach_payload, set_initial_state, set_payload
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.lab.messages import (
    CheckedInbox,
    Refused,
    check_channel,
    check_lcm_url,
    drain,
    open_lcm,
)
from satrise_drake.lab.realtime import StopSignals, collector_paused, wait_until
from satrise_drake.lab.robot_side import Robot, build_robot
from satrise_drake.runs.integration import choose_integration
from satrise_drake.runs.simulate import configure_simulator


@dataclass
class RobotReport:
    """What the robot did (``robot.json``)."""

    scenario: str
    period_s: float
    # Simulated seconds (the robot's clock) and the wall time they took.
    duration_s: float
    wall_time_s: float
    real_time_factor: float
    # Status messages published; ticks the simulation reached late (its period took longer
    # than a period: the status went out late); datagrams on the command channel, and those
    # the gate refused (not a command of the robot's size).
    statuses: int
    overruns: int
    commands: int
    refused_datagrams: int
    # Per period (``lab.guard.GuardCounts``).
    fresh: int
    stale: int
    held_off: int
    rejected: int
    clamped: int
    # Each change of what the robot applies: (time [s], "zero torque", "commanded" or
    # "refusing commands").
    holds: list = field(default_factory=list)
    # Periods in which more than one command came (one controller sends one per status:
    # a second controller, or commands sent by something else), and periods of a flood
    # (more than FLOOD_DATAGRAMS datagrams: none of them applied, so the hold-off runs).
    crowded: int = 0
    flooded: int = 0
    # Why it stopped: "duration" or "interrupted".
    stopped: str = "duration"
    # How a report is known as the package's own (an existing file is replaced only then).
    written_by: str = "satrise-drake robot"

    def to_dict(self) -> dict:
        return asdict(self)


# More datagrams than this on the command channel in one period is a flood: none applied.
FLOOD_DATAGRAMS = 50


class RobotRun:
    """``robot``'s Simulator, set up as ``simulate``'s (``configure_simulator``; an implicit
    scheme for an arm too stiff for the scenario's, as a sampled loop's,
    ``runs.integration.choose_integration``), the arm at the scenario's initial state (a
    payload from the start attached), and what a tick does: the status, the gate, the
    period."""

    def __init__(self, robot: Robot, scenario: Scenario):
        self.robot, self.scenario = robot, scenario
        config, _ = choose_integration(scenario, robot.plant, loop="sampled")
        self.simulator = configure_simulator(Simulator(robot.diagram), config)
        self.context = self.simulator.get_mutable_context()
        set_initial_state(robot.plant, self.context, scenario)
        set_payload(robot.plant, self.context, scenario)
        diagram = robot.diagram
        self._command = diagram.GetInputPort("command")
        self._commands = diagram.GetInputPort("commands")
        self._status = diagram.GetOutputPort("status")
        self._time = (diagram.GetInputPort("time_measured")
                      if diagram.HasInputPort("time_measured") else None)
        self.guard_context = robot.guard.GetMyContextFromRoot(self.context)
        self._command.FixValue(self.context, robot.messages.empty_command_value())
        self._commands.FixValue(self.context, [0.0])
        self.accepted = self.refused = 0
        self.last_refusal = ""

    def status(self) -> bytes:
        """The status of the Context's time, as the driver's status sender makes it."""
        if self._time is not None:
            self._time.FixValue(self.context, [self.context.get_time() + 0.5e-6])
        return self.robot.messages.status_bytes(self._status.EvalAbstract(self.context))

    def offer(self, data: bytes) -> bool:
        """Hands a datagram of the command channel to the receiver if it passes the gate
        (``lab.messages``); else counts it refused (``last_refusal`` says why)."""
        try:
            message = self.robot.messages.check_command(data, self.robot.num_joints)
        except Refused as refusal:
            self.refused += 1
            self.last_refusal = str(refusal)
            return False
        self.accept(message)
        return True

    def accept(self, message) -> None:
        """Hands a command that passed the gate to the receiver."""
        self._command.FixValue(self.context, self.robot.messages.command_value(message))
        self.accepted += 1
        self._commands.FixValue(self.context, [float(self.accepted)])

    def advance(self, t: float) -> None:
        """Advances to ``t``; a payload attached later than the start is attached on the
        way, at its time, between steps (as ``simulate`` does)."""
        payload, simulator = self.scenario.payload, self.simulator
        if payload.mass_kg > 0 and self.context.get_time() < payload.attach_time_s <= t:
            simulator.AdvanceTo(payload.attach_time_s)
            attach_payload(self.robot.plant, self.context, self.scenario)
        simulator.AdvanceTo(t)

    def port(self, name: str) -> np.ndarray:
        return self.robot.diagram.GetOutputPort(name).Eval(self.context)


def run_robot(scenario: Scenario, *, lcm_url: str = DEFAULT_LCM_URL,
              channels: tuple[str, str] | None = None, hold_off_s: float | None = None,
              duration_s: float = math.inf, lcm=None,
              on_ready: Callable[[], None] | None = None,
              on_change: Callable[[float, str], None] | None = None) -> RobotReport:
    """Runs ``scenario``'s robot in wall-clock time (the module docstring) for
    ``duration_s`` of its clock, or until interrupted (SIGINT, or SIGTERM made one), over
    ``lcm`` if given (a ``DrakeLcm`` shared in one process, such as ``memq://``) else
    ``lcm_url``, its ``(status, command)`` channels the driver's unless given; calls
    ``on_ready`` once it publishes, ``on_change(t, what)`` at each change of what it applies ("zero torque",
    "commanded", "refusing commands: <why>").

    Raises:
        ValueError: one line, for a scenario without a control period or a bad LCM URL.
    """
    lcm = lcm if lcm is not None else open_lcm(check_lcm_url(lcm_url))
    status_channel, command_channel = channels or scenario.driver.channels()
    check_channel(status_channel, "status")
    check_channel(command_channel, "command")
    robot = build_robot(scenario, hold_off_s=hold_off_s)
    period = robot.period_s
    run = RobotRun(robot, scenario)
    messages, n = robot.messages, robot.num_joints
    inbox = CheckedInbox(lcm, command_channel, lambda data: messages.check_command(data, n))
    holds = []
    said = ["zero torque"]

    def say(t: float, what: str) -> None:
        if what != said[0]:
            said[0] = what
            holds.append((round(t, 6), what))
            if on_change is not None:
                on_change(t, what)

    stopped, k, statuses, overruns, crowded, flooded = "duration", 0, 0, 0, 0, 0
    # Before the first status: a collection takes milliseconds; a signal stops it between
    # ticks.
    with collector_paused(), StopSignals() as signals:
        run.simulator.Initialize()
        if on_ready is not None:
            on_ready()
        start = time.perf_counter()
        try:
            while True:
                signals.check()
                # The tick of t_k: publish its status, take the newest command, then compute
                # the period to t_{k+1}.
                lcm.Publish(status_channel, run.status())
                statuses += 1
                if (k + 1) * period > duration_s + 1e-9:
                    break
                refused, count = inbox.refused, inbox.count
                drain(lcm)
                command = inbox.take()
                came = inbox.count - count
                if came + inbox.refused - refused > FLOOD_DATAGRAMS:
                    flooded += 1
                    say(k * period, f"refusing commands: a flood of "
                        f"{came + inbox.refused - refused} datagrams in one period")
                elif command is not None:
                    run.accept(command)
                if came > 1:
                    crowded += 1
                    if crowded == 1 and on_change is not None:
                        on_change(k * period, f"{came} commands in one period: more than one "
                                              "controller on the bus?")
                if inbox.refused > refused:
                    say(k * period, f"refusing commands: {inbox.last_refusal}")
                k += 1
                run.advance(k * period)
                state = robot.guard.guard_state(run.guard_context)
                say(k * period, "refusing commands: a torque that is not finite"
                    if state.refusing else "zero torque" if state.holding else "commanded")
                if wait_until(start + k * period) > 0.0:
                    overruns += 1
        except KeyboardInterrupt:
            stopped = "interrupted"
        wall = time.perf_counter() - start
    t = run.context.get_time()
    counts = robot.counts(run.context)
    return RobotReport(
        scenario=scenario.name, period_s=period, duration_s=t, wall_time_s=wall,
        real_time_factor=t / wall if wall > 0 else math.inf,
        statuses=statuses, overruns=overruns, commands=inbox.count + inbox.refused,
        refused_datagrams=inbox.refused,
        fresh=counts.fresh, stale=counts.stale, held_off=counts.held_off,
        rejected=counts.rejected, clamped=counts.clamped, holds=holds, crowded=crowded,
        flooded=flooded, stopped=stopped)
