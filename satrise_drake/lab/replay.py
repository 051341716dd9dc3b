"""replay(scenario, controller, log) -> Replay: a driven run's LCM log (``drive
--lcm-log``) replayed into the reports, with no robot.

Each status in the log is fed, in order, through the same gate, controller side and sampler
as in the run (``lab.sampler``), which rebuilds the run's log (``u`` and the
desired state too, which the messages do not carry) and checks itself: the torque it
computes for each status is compared with the command the run sent for it (the same
``utime``); on the same scenario, controller and gains they agree to the last bit.

Timing comes from the log's time stamps (the run's wall clock when it took a status up and
when it sent its command): the period between statuses as taken up, and the time from a
status to its command. The compute time is the replay's own per sample.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.scenario import Scenario
from satrise_drake.lab.controller_side import build_drive_controller
from satrise_drake.lab.lcm_log import read_log
from satrise_drake.lab.messages import Refused
from satrise_drake.lab.sampler import Sampler, Timing
from satrise_drake.runs.run import Run


@dataclass
class Replay:
    run: Run
    timing: Timing
    # Commands in the log matched to a status, and the largest difference between one of
    # them and the torque the replay computed for that status [N m].
    commands_compared: int
    max_command_difference_nm: float
    # A log cut inside an event (its writer killed): the byte where the cut event starts;
    # every whole event before it was replayed. None: the log is whole.
    cut_at_byte: int | None = None


def replay(scenario: Scenario, controller: str, path: str, *,
           channels: tuple[str, str] | None = None, duration_s: float | None = None) -> Replay:
    """Replays the LCM log at ``path`` (see the module docstring), its statuses up to
    ``duration_s`` of the robot's clock (default all).

    Raises:
        ValueError: one line: the file is not an LCM log or holds no status on the channel,
            the scenario or controller does not match it (joint count, clock).
    """
    side = build_drive_controller(scenario, controller)
    status_channel, command_channel = channels or side.scenario.driver.channels()
    messages, n = side.messages, side.num_joints
    try:
        events, cut = read_log(path)
    except OSError as error:
        raise ValueError(f"cannot read the LCM log {path!r}: {error.strerror}") from None
    statuses, commands = [], {}
    for event in events:
        try:
            if event.channel == status_channel:
                statuses.append((event.timestamp_us, messages.check_status(event.data, n)))
            elif event.channel == command_channel:
                command = messages.check_command(event.data, n)
                commands.setdefault(int(command.utime), (event.timestamp_us,
                                                         np.array(command.joint_torque)))
        except Refused:
            continue  # the run refused it too
    if not statuses:
        raise ValueError(f"{path}: no status of {n} joints on channel {status_channel!r} in "
                         f"this LCM log")
    first_utime = statuses[0][1].utime
    if duration_s is not None:
        statuses = [(stamp, status) for stamp, status in statuses
                    if (status.utime - first_utime) * 1e-6 <= duration_s + 1e-9]
    m = len(statuses)
    sampler = Sampler(side, m)
    periods, latency, compute = (np.full(m, np.nan) for _ in range(3))
    compared, difference = 0, 0.0
    start = time.perf_counter()
    for k, (stamp, status) in enumerate(statuses):
        begin = time.perf_counter()
        tau = sampler.torque(status)
        compute[k] = time.perf_counter() - begin
        if k:
            periods[k] = (stamp - statuses[k - 1][0]) * 1e-6
        sent = commands.get(status.utime)
        if sent is not None:
            latency[k] = (sent[0] - stamp) * 1e-6
            if sent[1].shape == (side.num_joints,):
                compared += 1
                difference = max(difference, float(np.max(np.abs(sent[1] - tau))))
        sampler.record(status, tau)
    run = sampler.run(time.perf_counter() - start)
    timing = Timing(periods, latency, compute, sampler.missed, side.period_s,
                    side.status_period_s)
    return Replay(run, timing, compared, difference, cut)
