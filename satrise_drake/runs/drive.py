"""drive(scenario, controller) -> DriveResult: a registered controller, sampled, driving a
robot over Drake's driver messages in wall-clock time, paced by the robot's status.

Each status (``assembly.driver_messages``) is one sample: its measured positions and
estimated velocities become the law's ``estimated_state``, the controller side's diagram
(``assembly.drive``) samples at the status's time (the robot's clock, counted from its first
status), and the torque ``M_hat(q) u (+ g_hat(q))`` goes back as a command answering that
status. Nothing here keeps time of its own: a late status is a late sample.

Each sample is ``runs.sampling``'s (the law's own sampled update, on demand).

Safety: every end of a run sends zero torque, the same way: the run's end, the watchdog (no
status for ``watchdog_s``: ``RobotLost``), a torque that is not finite (never sent), the
robot's clock going back, an interrupt, and an unexpected error (``RobotLost``, naming it);
a robot such as Drake's ``IiwaCommandReceiver`` keeps applying the last command it got, so
the last one is zero. A stop's zero-torque command is sent ``STOP_REPEATS`` times (a
datagram can be lost; the robot's hold-off is the last resort).

Timing, per sample: the period between statuses (as received), the time from a status's
arrival to its command being sent, the controller's own compute time, and the statuses
missed (a gap in the robot's clock of more than one period: the controller fell behind and
took the newest).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.drive import build_drive_controller
from satrise_drake.assembly.driver_messages import (
    DEFAULT_LCM_URL,
    DriverChannels,
    Inbox,
    decode_status,
    drain,
    encode_command,
    open_lcm,
)
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.realtime import collector_paused
from satrise_drake.runs.run import Run
from satrise_drake.runs.sampling import ClockWentBack, Sampler, Timing, finite

# Without a status for this many control periods, the controller stops.
WATCHDOG_PERIODS = 20
# A stop's zero-torque command goes out this many times: a UDP datagram can be lost.
STOP_REPEATS = 3
# How long the first status may take to come [s] (a robot starting up).
STARTUP_TIMEOUT_S = 30.0


class RobotLost(RuntimeError):
    """The run stopped for the robot's sake (no status, a non-finite torque): one line."""


@dataclass
class DriveSettings:
    """How a controller reaches its robot."""

    lcm_url: str = DEFAULT_LCM_URL
    channels: DriverChannels = field(default_factory=DriverChannels)
    # No status for this long stops the run [s]; None: WATCHDOG_PERIODS periods.
    watchdog_s: float | None = None
    startup_timeout_s: float = STARTUP_TIMEOUT_S
    # An LCM log file to record every status received and command sent to ("": none).
    lcm_log: str = ""


@dataclass
class DriveResult:
    run: Run
    timing: Timing


def drive(scenario: Scenario, controller: str, settings: DriveSettings | None = None, *,
          duration_s: float | None = None, progress=None, lcm=None,
          on_listening=None) -> DriveResult:
    """Drives the robot of ``settings`` (see the module docstring) with ``controller`` on
    ``scenario`` for ``duration_s`` of the robot's clock (default the scenario's), over
    ``lcm`` if given (a ``DrakeLcm`` shared with a robot in the same process, such as
    ``memq://``), else over ``settings.lcm_url``; ``on_listening()`` is called once it
    listens for statuses.

    Raises:
        ValueError: one line: a continuous scenario, a controller that does not apply, a
            robot of another joint count, a bad LCM URL.
        RobotLost: no first status within the startup timeout, the watchdog, a non-finite
            torque, the robot's clock going back (zero torque was sent).
        KeyboardInterrupt: after sending zero torque.
    """
    settings = settings or DriveSettings()
    side = build_drive_controller(scenario, controller)
    n, period = side.num_joints, side.period_s
    duration = side.scenario.duration_s if duration_s is None else float(duration_s)
    watchdog = WATCHDOG_PERIODS * period if settings.watchdog_s is None else settings.watchdog_s
    if not (math.isfinite(watchdog) and watchdog >= period):
        raise ValueError(f"the watchdog must be at least one period ({period:g} s); got "
                         f"{watchdog}")
    lcm = lcm if lcm is not None else open_lcm(settings.lcm_url)
    record = open_lcm(f"file://{settings.lcm_log}?mode=w") if settings.lcm_log else None
    inbox = Inbox(lcm, settings.channels.status)
    if on_listening is not None:
        on_listening()
    samples = int(duration / period) + 2
    sampler = Sampler(side, samples)
    periods, latency, compute = (np.full(samples, np.nan) for _ in range(3))

    def send(utime: int, position, torque, repeat: int = 1) -> None:
        data = encode_command(utime, position, torque)
        for _ in range(repeat):
            lcm.Publish(settings.channels.command, data)
        if record is not None:
            record.Publish(settings.channels.command, data)

    def stop(status) -> None:
        """Zero torque answering ``status``, ``STOP_REPEATS`` times."""
        send(status.utime, status.position, np.zeros(n), repeat=STOP_REPEATS)

    t = 0.0

    with collector_paused():
        status = _wait_first(lcm, inbox, settings)
        if status.position.size != n or status.velocity.size != n:
            # Refused before any command: a command of this size is not the robot's.
            raise ValueError(f"the robot has {status.position.size} joints, the scenario {n}")
        data, arrival, previous_arrival = inbox.data, inbox.arrived, None
        wall_start = time.perf_counter()
        try:
            while True:
                begin = time.perf_counter()
                if record is not None:  # its time stamp: when the status was taken up
                    record.Publish(settings.channels.status, data)
                try:
                    tau = sampler.torque(status)
                except ClockWentBack as error:
                    raise RobotLost(f"{error}; sent zero torque and stopped") from None
                t = sampler.time_of(status)
                if not finite(tau):
                    raise RobotLost(f"the controller's torque went non-finite at t = {t:.3f} s; "
                                    "sent zero torque and stopped")
                send(status.utime, status.position, tau)
                sent = time.perf_counter()
                k = sampler.k
                latency[k], compute[k] = sent - arrival, sent - begin
                if previous_arrival is not None:
                    periods[k] = arrival - previous_arrival
                sampler.record(status, tau)
                if progress is not None and sampler.k % 250 == 0:
                    progress(t, duration)
                if t >= duration - 0.5 * period or sampler.full:
                    break
                previous_arrival = arrival
                data = _wait_next(lcm, inbox, watchdog, t, period)
                arrival, status = inbox.arrived, decode_status(data)
        except (RobotLost, KeyboardInterrupt):
            raise
        except Exception as error:
            raise RobotLost(f"an unexpected error after t = {t:.3f} s: {type(error).__name__}: "
                            f"{str(error)[:200]}; sent zero torque and stopped") from error
        finally:
            stop(status)  # every end: the robot keeps applying the last command it got
            record = None  # the log file is closed with its LCM
    wall = time.perf_counter() - wall_start
    k = sampler.k
    return DriveResult(sampler.run(wall), Timing(periods[:k], latency[:k], compute[:k],
                                                 sampler.missed, period))


def _wait_first(lcm, inbox: Inbox, settings: DriveSettings):
    deadline = time.perf_counter() + settings.startup_timeout_s
    while inbox.count == 0:
        if time.perf_counter() > deadline:
            raise RobotLost(f"no status from the robot on {settings.lcm_url} channel "
                            f"{settings.channels.status!r} within {settings.startup_timeout_s:g} s")
        lcm.HandleSubscriptions(10)
    return decode_status(inbox.take())


def _wait_next(lcm, inbox: Inbox, watchdog: float, t: float, period: float) -> bytes:
    """The next status's bytes (the newest, if several came); past the watchdog,
    ``RobotLost`` (the run sends zero torque as it ends).

    It waits in the socket (woken by the status, at most a millisecond at a time, to watch
    the clock): on the 2-core machine this was measured on (``docs/lab.md``), a controller
    that polled without sleeping took a core from the robot and made its statuses less
    regular (p99 of the period 1.42-1.47 ms against 1.12-1.14 ms), for 0.05 ms less at the
    p99 of the status-to-command time."""
    last = inbox.arrived
    while True:
        drain(lcm, 1)
        data = inbox.take()
        if data is not None:
            return data
        age = time.perf_counter() - last
        if age > watchdog:
            raise RobotLost(f"no status from the robot for {age * 1e3:.1f} ms after t = "
                            f"{t:.3f} s (the watchdog is {watchdog * 1e3:g} ms, "
                            f"{watchdog / period:g} periods); sent zero torque and stopped")
