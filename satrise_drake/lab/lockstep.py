"""lockstep(scenario, controller) -> Run: a driven run without the wall clock: the robot side
(``lab.robot``) and the controller side (``lab.sampler``) in one process, in turn, over the
same messages and through the same gate.

Each command is applied one status period after its status, as the driver applies it when
every command is fresh (``lab.robot_side``): the run isolates what the driver's structure
costs (that period of delay) from what the wall clock adds (late statuses, stale commands).
Against ``simulate`` on the same sampled scenario, where the law's torque is applied from
the sample that computed it, the difference is that delay: with ``delay_periods=0`` the
steady-state errors are ``simulate``'s (measured within 1.1 % over the paper's 30 s; the
first samples of the transient differ).
"""

from __future__ import annotations

import time

from satrise_drake.assembly.scenario import Scenario
from satrise_drake.lab.controller_side import build_drive_controller
from satrise_drake.lab.robot import RobotRun
from satrise_drake.lab.robot_side import build_robot
from satrise_drake.lab.sampler import Sampler, finite
from satrise_drake.runs.run import Run


def lockstep(scenario: Scenario, controller: str, *, duration_s: float | None = None,
             delay_periods: int = 1) -> Run:
    """The driven run of ``scenario`` with ``controller``, stepped (see the module docstring),
    for ``duration_s`` (default the scenario's). With ``delay_periods=0`` each command is
    applied from its own status on, as in ``simulate``: the check that the two sides over
    their messages make the simulation's loop.

    Raises:
        ValueError: one line: a continuous scenario, a controller that does not apply, a
            delay other than 0 or 1 period.
    """
    if delay_periods not in (0, 1):
        raise ValueError(f"the lockstep delay is 0 or 1 period; got {delay_periods!r}")
    side = build_drive_controller(scenario, controller)
    s, n, period = side.scenario, side.num_joints, side.status_period_s
    duration = s.duration_s if duration_s is None else float(duration_s)
    # A hold-off longer than the run: in lockstep every command comes.
    robot = build_robot(s, hold_off_s=duration + 2 * period)
    run = RobotRun(robot, s)
    messages = robot.messages
    steps = round(duration / period)
    sampler = Sampler(side, steps + 1)
    start = time.perf_counter()
    run.simulator.Initialize()
    failure = None
    for k in range(steps + 1):
        status = messages.check_status(run.status(), n)
        tau = sampler.torque(status)
        if not finite(tau):
            failure = f"the controller's torque went non-finite at t = {k * period:.3f} s"
            sampler.record(status, tau)
            break
        sampler.record(status, tau)
        if k == steps:
            break
        command = sampler.command()
        if delay_periods == 0:
            run.offer(command)
        # With the delay, the period to t_{k+1} runs on the answer to t_{k-1} (the guard
        # takes it at t_k); this answer comes after, for the guard at t_{k+1}.
        run.advance((k + 1) * period)
        if delay_periods == 1:
            run.offer(command)
    return sampler.run(time.perf_counter() - start, failure)
