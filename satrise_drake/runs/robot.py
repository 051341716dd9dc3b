"""run_robot(scenario) -> RobotReport: the robot side simulated in wall-clock time behind the
driver messages (``assembly.robot``), until its duration or an interrupt."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from satrise_drake.assembly.driver_messages import DEFAULT_LCM_URL, DriverChannels
from satrise_drake.assembly.robot import build_robot
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.simulate import configure_simulator

# Drake paces the simulation in chunks of this much simulated time between returns to
# Python (where an interrupt is heard) [s].
CHUNK_S = 0.05


@dataclass
class RobotReport:
    """What the robot did (``robot.json``)."""

    scenario: str
    period_s: float
    # Simulated seconds (the robot's clock) and the wall time they took.
    duration_s: float
    wall_time_s: float
    real_time_factor: float
    # Status messages published, commands received.
    statuses: int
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


def run_robot(scenario: Scenario, *, lcm_url: str = DEFAULT_LCM_URL,
              channels: DriverChannels = DriverChannels(), hold_off_s: float | None = None,
              duration_s: float = math.inf,
              on_ready: Callable[[], None] | None = None,
              on_hold: Callable[[float, bool], None] | None = None) -> RobotReport:
    """Runs ``scenario``'s robot in wall-clock time (Drake's real-time pacing) for
    ``duration_s`` of its clock, or until interrupted (SIGINT, or SIGTERM made one); calls
    ``on_ready`` once it publishes, ``on_hold(t, holding)`` at each change of the hold-off.

    Raises:
        ValueError: one line, for a scenario without a control period or a bad LCM URL.
    """
    try:
        lcm = DrakeLcm(lcm_url)
    except RuntimeError as error:
        raise ValueError(f"cannot open LCM at {lcm_url!r}: "
                         f"{str(error).strip().splitlines()[0]}") from None
    holds = []

    def hold(t: float, holding: bool) -> None:
        holds.append((round(t, 6), "zero torque" if holding else "commanded"))
        if on_hold is not None:
            on_hold(t, holding)

    robot = build_robot(scenario, lcm, channels=channels, hold_off_s=hold_off_s, on_hold=hold)
    simulator = configure_simulator(Simulator(robot.diagram), scenario.simulation)
    simulator.set_target_realtime_rate(1.0)
    context = simulator.get_mutable_context()
    plant_context = robot.plant.GetMyMutableContextFromRoot(context)
    robot.plant.SetPositions(plant_context, np.radians(scenario.initial_position_deg))
    robot.plant.SetVelocities(plant_context, np.radians(scenario.initial_velocity_deg_s))
    simulator.Initialize()
    if on_ready is not None:
        on_ready()
    start = time.perf_counter()
    stopped = "duration"
    try:
        while context.get_time() < duration_s - 1e-12:
            simulator.AdvanceTo(min(context.get_time() + CHUNK_S, duration_s))
    except KeyboardInterrupt:
        stopped = "interrupted"
    wall = time.perf_counter() - start
    t = context.get_time()
    counts = robot.counts(context)
    return RobotReport(
        scenario=scenario.name, period_s=robot.period_s, duration_s=t, wall_time_s=wall,
        real_time_factor=t / wall if wall > 0 else math.inf,
        statuses=int(round(t / robot.period_s)) + 1, commands=robot.inbox.count,
        fresh=counts.fresh, stale=counts.stale, held_off=counts.held_off,
        rejected=counts.rejected, clamped=counts.clamped, holds=holds, stopped=stopped)
