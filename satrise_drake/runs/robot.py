"""run_robot(scenario) -> RobotReport: the robot side simulated in wall-clock time behind the
driver messages (``assembly.robot``), until its duration or an interrupt.

The run is a driver's loop, not Drake's real-time pacing: at each tick ``t_k`` of the wall
clock it publishes the status of ``t_k`` at once, then simulates the period to ``t_{k+1}``
(the guard applying the newest command) and waits for the next tick. Drake's pacing would
publish each status at the end of the step that reaches it, as late as that step took to
compute (measured here: 6 % of the periods between statuses above 1.1 ms, against 1.5 % for
the tick).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

from pydrake.systems.analysis import Simulator

from satrise_drake.assembly.driver_messages import (
    DEFAULT_LCM_URL,
    DriverChannels,
    encode_status,
    open_lcm,
)
from satrise_drake.assembly.experiment import attach_payload, set_initial_state, set_payload
from satrise_drake.assembly.robot import Robot, build_robot
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.integration import choose_integration
from satrise_drake.runs.realtime import collector_paused, wait_until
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
    # than a period: the status went out late); commands received.
    statuses: int
    overruns: int
    commands: int
    # Per control period (``systems.command_guard.GuardCounts``).
    fresh: int
    stale: int
    held_off: int
    rejected: int
    clamped: int
    # Each change of the hold-off: (time [s], "zero torque" or "commanded").
    holds: list = field(default_factory=list)
    # Why it stopped: "duration" or "interrupted".
    stopped: str = "duration"

    def to_dict(self) -> dict:
        return asdict(self)


def robot_simulator(robot: Robot, scenario: Scenario) -> tuple[Simulator, list]:
    """A Simulator of ``robot`` set up as ``simulate``'s (``configure_simulator``; an implicit
    scheme for an arm too stiff for the scenario's, as a sampled loop's,
    ``runs.integration.choose_integration``), the arm at the scenario's initial state (a
    payload from the start attached), and the ports a status is read from:
    ``measured_state``, ``commanded_torque``, ``applied_torque``."""
    config, _ = choose_integration(scenario, robot.plant, loop="sampled")
    simulator = configure_simulator(Simulator(robot.diagram), config)
    context = simulator.get_mutable_context()
    set_initial_state(robot.plant, context, scenario)
    set_payload(robot.plant, context, scenario)
    ports = [robot.diagram.GetOutputPort(name) for name in
             ("measured_state", "commanded_torque", "applied_torque")]
    return simulator, ports


def advance_robot(simulator: Simulator, robot: Robot, scenario: Scenario, t: float) -> None:
    """Advances ``robot``'s ``simulator`` to ``t``; a payload attached later than the start
    is attached on the way, at its time, between steps (as ``simulate`` does)."""
    payload = scenario.payload
    if payload.mass_kg > 0 and simulator.get_context().get_time() < payload.attach_time_s <= t:
        simulator.AdvanceTo(payload.attach_time_s)
        attach_payload(robot.plant, simulator.get_mutable_context(), scenario)
    simulator.AdvanceTo(t)


def run_robot(scenario: Scenario, *, lcm_url: str = DEFAULT_LCM_URL,
              channels: DriverChannels | None = None, hold_off_s: float | None = None,
              duration_s: float = math.inf,
              on_ready: Callable[[], None] | None = None,
              on_hold: Callable[[float, bool], None] | None = None) -> RobotReport:
    """Runs ``scenario``'s robot in wall-clock time (the module docstring) for
    ``duration_s`` of its clock, or until interrupted (SIGINT, or SIGTERM made one); calls
    ``on_ready`` once it publishes, ``on_hold(t, holding)`` at each change of the hold-off.

    Raises:
        ValueError: one line, for a scenario without a control period or a bad LCM URL.
    """
    lcm = open_lcm(lcm_url)
    holds = []

    def hold(t: float, holding: bool) -> None:
        holds.append((round(t, 6), "zero torque" if holding else "commanded"))
        if on_hold is not None:
            on_hold(t, holding)

    channels = channels or DriverChannels()
    robot = build_robot(scenario, lcm, channels=channels,
                        hold_off_s=hold_off_s, on_hold=hold)
    period = robot.period_s
    simulator, ports = robot_simulator(robot, scenario)
    context = simulator.get_mutable_context()
    n = robot.plant.num_velocities()
    stopped, k, overruns = "duration", 0, 0
    with collector_paused():  # before the first status: a collection takes milliseconds
        simulator.Initialize()
        if on_ready is not None:
            on_ready()
        start = time.perf_counter()
        try:
            while True:
                # The tick of t_k: publish its status, then compute the period to t_{k+1}.
                state, commanded, applied = (port.Eval(context) for port in ports)
                lcm.Publish(channels.status, encode_status(
                    round(k * period * 1e6), state[:n], state[n:], commanded, applied))
                if (k + 1) * period > duration_s + 1e-9:
                    break
                k += 1
                advance_robot(simulator, robot, scenario, k * period)
                if wait_until(start + k * period) > 0.0:
                    overruns += 1
        except KeyboardInterrupt:
            stopped = "interrupted"
        wall = time.perf_counter() - start
    t = context.get_time()
    counts = robot.counts(context)
    return RobotReport(
        scenario=scenario.name, period_s=robot.period_s, duration_s=t, wall_time_s=wall,
        real_time_factor=t / wall if wall > 0 else math.inf,
        statuses=k + 1, overruns=overruns, commands=robot.inbox.count,
        fresh=counts.fresh, stale=counts.stale, held_off=counts.held_off,
        rejected=counts.rejected, clamped=counts.clamped, holds=holds, stopped=stopped)
