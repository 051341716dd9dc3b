"""lockstep(scenario, controller) -> Run: a driven run without the wall clock: the robot side
(``assembly.robot``) and the controller side (``runs.sampling``) in one process, in turn, over
the same messages (LCM ``memq://``).

Each command is applied one period after its status, as the driver applies it when every
command is fresh (``assembly.robot``): the run isolates what the driver's structure costs
(that period of delay) from what the wall clock adds (late statuses, stale commands).
Against ``simulate`` on the same sampled scenario, where the law's torque is applied from the
sample that computed it, the difference is that delay: with ``delay_periods=0`` the
steady-state errors are ``simulate``'s (measured within 1.1 % over the paper's 30 s; the
first samples of the transient differ).
"""

from __future__ import annotations

import time

from pydrake.lcm import DrakeLcm

from satrise_drake.assembly.drive import build_drive_controller
from satrise_drake.assembly.driver_messages import DriverChannels, Status, encode_command
from satrise_drake.assembly.robot import build_robot
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.robot import advance_robot, robot_simulator
from satrise_drake.runs.run import Run
from satrise_drake.runs.sampling import Sampler, finite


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
    s, n, period = side.scenario, side.num_joints, side.period_s
    duration = s.duration_s if duration_s is None else float(duration_s)
    lcm, channels = DrakeLcm("memq://"), DriverChannels()
    # A hold-off longer than the run: in lockstep every command comes.
    robot = build_robot(s, lcm, channels=channels, hold_off_s=duration + 2 * period)
    simulator, ports = robot_simulator(robot, s)
    context = simulator.get_mutable_context()
    steps = round(duration / period)
    sampler = Sampler(side, steps + 1)
    start = time.perf_counter()
    simulator.Initialize()
    failure = None
    for k in range(steps + 1):
        state, commanded, applied = (port.Eval(context).copy() for port in ports)
        utime = round(k * period * 1e6)
        status = Status(utime, state[:n], state[n:], commanded, applied)
        tau = sampler.torque(status)
        if not finite(tau):
            failure = f"the controller's torque went non-finite at t = {k * period:.3f} s"
            sampler.record(status, tau)
            break
        sampler.record(status, tau)
        if k == steps:
            break
        command = encode_command(utime, status.position, tau)
        if delay_periods == 0:
            lcm.Publish(channels.command, command)
        # With the delay, the period to t_{k+1} runs on the answer to t_{k-1} (the guard
        # takes it at t_k); this answer comes after, for the guard at t_{k+1}.
        advance_robot(simulator, robot, s, (k + 1) * period)
        if delay_periods == 1:
            lcm.Publish(channels.command, command)
    return sampler.run(time.perf_counter() - start, failure)
