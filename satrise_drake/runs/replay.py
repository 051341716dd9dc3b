"""replay(scenario, controller, log) -> Replay: a driven run's LCM log (``drive
--lcm-log``) replayed into the reports, with no robot.

Each status in the log is fed, in order, through the same controller side and the same
sampler as in the run (``runs.sampling``), which rebuilds the run's log (``u`` and the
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

from satrise_drake.assembly.drive import build_drive_controller
from satrise_drake.assembly.driver_messages import DriverChannels, decode_command, decode_status
from satrise_drake.assembly.lcm_log import read_events
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.run import Run
from satrise_drake.runs.sampling import Sampler, Timing


@dataclass
class Replay:
    run: Run
    timing: Timing
    # Commands in the log matched to a status, and the largest difference between one of
    # them and the torque the replay computed for that status [N m].
    commands_compared: int
    max_command_difference_nm: float


def replay(scenario: Scenario, controller: str, path: str, *,
           channels: DriverChannels | None = None, duration_s: float | None = None) -> Replay:
    """Replays the LCM log at ``path`` (see the module docstring), its statuses up to
    ``duration_s`` of the robot's clock (default all).

    Raises:
        ValueError: one line: the file is not an LCM log or holds no status on the channel,
            the scenario or controller does not match it (joint count, clock).
    """
    channels = channels or DriverChannels()
    side = build_drive_controller(scenario, controller)
    try:
        events = list(read_events(path))
    except OSError as error:
        raise ValueError(f"cannot read the LCM log {path!r}: {error.strerror}") from None
    statuses, commands = [], {}
    for event in events:
        if event.channel == channels.status:
            statuses.append((event.timestamp_us, decode_status(event.data)))
        elif event.channel == channels.command:
            command = decode_command(event.data)
            if command is not None:
                commands.setdefault(command[0], (event.timestamp_us, command[1]))
    if not statuses:
        raise ValueError(f"{path}: no status on channel {channels.status!r} in this LCM log")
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
    timing = Timing(periods, latency, compute, sampler.missed, side.period_s)
    return Replay(run, timing, compared, difference)
