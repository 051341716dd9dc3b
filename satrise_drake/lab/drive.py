"""drive(scenario, controller) -> DriveResult: a registered controller, sampled, driving a
robot over its driver's messages in wall-clock time, paced by the robot's status.

Each status that passes the gate (``lab.messages``) is one sample: Drake's status receiver
gives the law its ``estimated_state`` (``lab.controller_side``), the law samples at the
status's time (the robot's clock, counted from its first status; once per control period of
the time since the previous status), and Drake's command sender makes the torque command,
stamped with the status's ``utime``. Nothing here keeps time of its own: a late status is a
late sample.

A safe start: before the first command the measured pose is checked against the run's start
(the scenario's initial pose); beyond ``start_tolerance_deg`` the run is refused before any
command (``start="check"``), or the trajectory is made to start from the measured pose
(``start="from-measured"``: the scenario's ``trajectory_from_initial_position``, with that
pose).

A safe end: every end of a run after its first status sends zero torque, the same way (the
run's end, the watchdog, a torque that is not finite, never sent, the robot's clock going
back, a status refused by the gate, an interrupt, an unexpected error); a robot such as
Drake's ``IiwaCommandReceiver`` keeps applying the last command it got, so the last one is
zero (on top of the driver's gravity compensation). The zero-torque command goes out
``STOP_REPEATS`` times, ``STOP_SPACING_S`` apart (a datagram can be lost, and datagrams
sent back to back were lost together; the robot's hold-off is the last resort).
The result always holds what ran and why it stopped (``DriveResult.stop``).

Timing, per sample: the period between statuses (as received), the time from a status's
arrival to its command being sent, the controller's own compute time, and the statuses
missed (a gap in the robot's clock of more than one status period).
"""

from __future__ import annotations

import collections
import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.driver import (
    DEFAULT_LCM_URL,
    START_TOLERANCE_DEG,
    STARTUP_TIMEOUT_S,
    STOP_REPEATS,
    STOP_SPACING_S,
)
from satrise_drake.assembly.limits import LIMITS
from satrise_drake.assembly.scenario import Scenario, validate_scenario
from satrise_drake.lab.controller_side import build_drive_controller
from satrise_drake.lab.lcm_log import MARKER, MARKER_CHANNEL
from satrise_drake.lab.messages import (
    CheckedInbox,
    WrongJointCount,
    check_channel,
    check_lcm_url,
    drain,
    open_lcm,
)
from satrise_drake.lab.realtime import StopSignals, collector_paused
from satrise_drake.lab.sampler import MAX_GAP_S, ClockWentBack, Sampler, Timing, finite
from satrise_drake.runs.run import Run

START_MODES = ("check", "from-measured")


class RobotLost(RuntimeError):
    """No robot to drive: no first status within the startup timeout (one line)."""


@dataclass
class DriveSettings:
    """How a controller reaches its robot."""

    lcm_url: str = DEFAULT_LCM_URL
    # The (status, command) channels; None: the driver's (``assembly.driver.MESSAGES``).
    channels: tuple[str, str] | None = None
    # No status for this long stops the run [s]; None: the driver's watchdog_periods.
    watchdog_s: float | None = None
    startup_timeout_s: float = STARTUP_TIMEOUT_S
    # An LCM log file to record every status received and command sent to ("": none).
    lcm_log: str = ""
    # What a measured start pose beyond the tolerance does: "check" refuses the run,
    # "from-measured" starts the trajectory there.
    start: str = "check"
    start_tolerance_deg: float = START_TOLERANCE_DEG


@dataclass
class Stop:
    """Why a driven run ended: ``reason`` ("duration", "watchdog", "non-finite torque",
    "clock went back", "refused status", "interrupted", "unexpected error"), one line of
    detail, the run's time then [s], and whether it is a fault (exit 1)."""

    reason: str
    detail: str
    at_s: float
    fault: bool

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class DriveResult:
    run: Run
    timing: Timing
    stop: Stop = field(default_factory=lambda: Stop("duration", "", 0.0, False))
    # The trajectory was moved to start from the measured pose (start="from-measured").
    started_from_measured: bool = False


class CommandWatch:
    """The command channel as this controller hears it (LCM delivers a process's own
    datagrams to it too): a datagram that is not one it sent (a second controller, or
    commands from anything else) is counted in ``foreign``."""

    def __init__(self, lcm, channel: str):
        self._sent = collections.Counter()
        self.foreign = 0
        lcm.Subscribe(channel, self._on_message)

    def expect(self, data: bytes, copies: int = 1) -> None:
        self._sent[data] += copies

    def _on_message(self, data) -> None:
        data = bytes(data)
        if self._sent[data] > 0:
            self._sent[data] -= 1
            if not self._sent[data]:
                del self._sent[data]
        else:
            self.foreign += 1


class _Stopped(Exception):
    def __init__(self, reason: str, detail: str):
        super().__init__(detail)
        self.reason, self.detail = reason, detail


def drive(scenario: Scenario, controller: str, settings: DriveSettings | None = None, *,
          duration_s: float | None = None, progress=None, lcm=None,
          on_listening=None) -> DriveResult:
    """Drives the robot of ``settings`` (see the module docstring) with ``controller`` on
    ``scenario`` for ``duration_s`` of the robot's clock (default the scenario's), over
    ``lcm`` if given (a ``DrakeLcm`` shared with a robot in the same process, such as
    ``memq://``), else over ``settings.lcm_url``; ``on_listening()`` is called once it
    listens for statuses.

    Raises:
        ValueError: one line, before any command: a continuous scenario, a controller that
            does not apply, a robot of another joint count or one that is not where the run
            starts (``start="check"``), a bad LCM URL or setting.
        RobotLost: no first status within the startup timeout (nothing was sent).
    """
    settings = settings or DriveSettings()
    if settings.start not in START_MODES:
        raise ValueError(f"the start must be one of {', '.join(START_MODES)}; got "
                         f"{settings.start!r}")
    side = build_drive_controller(scenario, controller)
    n, period, status_period = side.num_joints, side.period_s, side.status_period_s
    driver = side.scenario.driver
    status_channel, command_channel = settings.channels or driver.channels()
    duration = side.scenario.duration_s if duration_s is None else float(duration_s)
    watchdog = (driver.watchdog_periods * status_period if settings.watchdog_s is None
                else settings.watchdog_s)
    if not (math.isfinite(watchdog) and watchdog >= status_period):
        raise ValueError(f"the watchdog must be at least one status period "
                         f"({status_period:g} s); got {watchdog}")
    # One row per status: refused before anything is allocated where it would not fit.
    samples = int(duration / status_period) + 2
    if samples > LIMITS.log_samples:
        raise ValueError(f"a run of {duration:g} s with a status every {status_period:g} s "
                         f"would log {samples:,} samples; at most {LIMITS.log_samples:,}")
    lcm = lcm if lcm is not None else open_lcm(check_lcm_url(settings.lcm_url))
    for channel, what in ((status_channel, "status"), (command_channel, "command")):
        check_channel(channel, what)
    record = open_lcm(f"file://{settings.lcm_log}?mode=w") if settings.lcm_log else None
    if record is not None:  # the log's first event says whose it is (lab.lcm_log)
        record.Publish(MARKER_CHANNEL, MARKER)
    messages = side.messages
    inbox = CheckedInbox(lcm, status_channel, lambda data: messages.check_status(data, n))
    watch = CommandWatch(lcm, command_channel)
    if on_listening is not None:
        on_listening()

    def send(data: bytes, repeat: int = 1) -> None:
        watch.expect(data, repeat)
        for copy in range(repeat):
            if copy:  # apart: datagrams sent back to back are lost together (measured)
                time.sleep(STOP_SPACING_S)
            lcm.Publish(command_channel, data)
        if record is not None:
            record.Publish(command_channel, data)

    with collector_paused(), StopSignals() as signals:
        status = _first_status(lcm, inbox, settings, status_channel, signals)
        moved = False
        offset = _start_offset(side.scenario, messages.measured_position(status))
        if offset is not None and offset[1] > settings.start_tolerance_deg:
            if settings.start == "check":
                joint, off, measured, start = offset
                raise ValueError(
                    f"the robot is not where the run starts: joint "
                    f"{side.scenario.model_facts().joint_names[joint]} at {measured:.2f} deg, "
                    f"the run's start {start:.2f} deg ({off:.2f} deg off, the tolerance "
                    f"{settings.start_tolerance_deg:g} deg); move it there, or start the "
                    f"trajectory from the measured pose (--start from-measured)")
            side = build_drive_controller(
                _from_measured(side.scenario, messages.measured_position(status)), controller)
            moved = True
            # The run starts at the newest status that came while it was built (or, if none
            # came, at the one measured).
            drain(lcm)
            status = inbox.take() or status
        sampler = Sampler(side, samples)
        periods, latency, compute = (np.full(samples, np.nan) for _ in range(3))
        data, arrival, previous_arrival = inbox.data, inbox.arrived, None
        stop = Stop("duration", "", 0.0, False)
        t = 0.0
        wall_start = time.perf_counter()
        try:
            while True:
                begin = time.perf_counter()
                if record is not None:  # its time stamp: when the status was taken up
                    record.Publish(status_channel, data)
                # The robot's clock may run ahead of this side's by what this side fell
                # behind (it takes the newest status), not by more than that and a second.
                sampler.max_gap_s = MAX_GAP_S + (arrival - previous_arrival
                                                 if previous_arrival is not None else 0.0)
                try:
                    tau = sampler.torque(status)
                except ClockWentBack as error:
                    raise _Stopped("clock went back", str(error)) from None
                t = sampler.time_of(int(status.utime))
                if not finite(tau):
                    raise _Stopped("non-finite torque",
                                   f"the controller's torque went non-finite at t = {t:.3f} s")
                send(sampler.command())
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
                status = _wait_next(lcm, inbox, watchdog, t, status_period, signals)
                if watch.foreign:
                    raise _Stopped("another controller", f"{watch.foreign} command(s) this "
                                   f"controller did not send came on {command_channel!r} by "
                                   f"t = {t:.3f} s: another controller on the robot's bus")
                data, arrival = inbox.data, inbox.arrived
        except _Stopped as stopped:
            stop = Stop(stopped.reason, stopped.detail, t, True)
        except KeyboardInterrupt:
            stop = Stop("interrupted", f"interrupted at t = {t:.3f} s", t, False)
        except Exception as error:  # noqa: BLE001 (any error: the arm gets zero torque)
            stop = Stop("unexpected error", f"an unexpected error after t = {t:.3f} s: "
                        f"{type(error).__name__}: {str(error)[:200]}", t, True)
        finally:
            # Every end: the robot keeps applying the last command it got.
            send(messages.zero_command(n, int(status.utime)), repeat=STOP_REPEATS)
            record = None  # the log file is closed with its LCM
    wall = time.perf_counter() - wall_start
    k = sampler.k
    if stop.reason == "duration":
        stop.at_s = t
    failure = stop.detail if stop.reason == "non-finite torque" else None
    return DriveResult(sampler.run(wall, failure),
                       Timing(periods[:k], latency[:k], compute[:k], sampler.missed, period,
                              status_period, inbox.refused, _first_refused(inbox, sampler)),
                       stop, moved)


def _first_status(lcm, inbox: CheckedInbox, settings: DriveSettings, channel: str,
                  signals: StopSignals):
    """The first status (a robot of another joint count is refused here, before any
    command; a datagram that is no status at all is passed over)."""
    deadline = time.perf_counter() + settings.startup_timeout_s
    while inbox.count == inbox.taken:
        if isinstance(inbox.last_refusal, WrongJointCount):
            raise ValueError(f"the robot's status is {inbox.last_refusal}")
        if time.perf_counter() > deadline:
            raise RobotLost(f"no status from the robot on {settings.lcm_url} channel "
                            f"{channel!r} within {settings.startup_timeout_s:g} s")
        drain(lcm, 10)  # the newest of any waiting
        signals.check()
    return inbox.take()


def _first_refused(inbox: CheckedInbox, sampler: Sampler) -> str:
    """When the first refused datagram came (after the status of which run time) and why."""
    if inbox.first_refusal is None:
        return ""
    before, refusal = inbox.first_refusal
    when = (f"after t = {sampler.time_of(int(before.utime)):.3f} s" if before is not None
            else "before the first status")
    return f"{when}: {refusal}"


def _start_offset(scenario: Scenario, position):
    """``(joint, |offset| [deg], measured [deg], start [deg])`` of the joint farthest from
    the run's start (the scenario's initial pose) for the measured ``position`` [rad], or
    None for a pose that is not finite (the run's own checks stop it at once)."""
    measured = np.degrees(np.asarray(position, dtype=float))
    if not np.all(np.isfinite(measured)):
        return None
    start = np.asarray(scenario.initial_position_deg, dtype=float)
    off = np.abs(measured - start)
    joint = int(np.argmax(off))
    return joint, float(off[joint]), float(measured[joint]), float(start[joint])


def _from_measured(scenario: Scenario, position) -> Scenario:
    """``scenario`` with its trajectory starting from the measured ``position`` [rad]: its
    ``trajectory_from_initial_position`` with that pose, resolved as a scenario file's is."""
    measured = np.degrees(np.asarray(position, dtype=float)).tolist()
    return validate_scenario(scenario.replace(initial_position_deg=measured,
                                              trajectory_from_initial_position=True))


def _wait_next(lcm, inbox: CheckedInbox, watchdog: float, t: float, period: float,
               signals: StopSignals):
    """The next status (the newest, if several came; a datagram that is not a status of the
    robot's joints is refused and counted by the inbox, and the wait goes on); past the
    watchdog since the last status, a stop.

    It waits in the socket (woken by the status, at most a millisecond at a time, to watch
    the clock): on the 2-core machine this was measured on (``docs/lab.md``), a controller
    that polled without sleeping took a core from the robot and made its statuses less
    regular (p99 of the period 1.42-1.47 ms against 1.12-1.14 ms), for 0.05 ms less at the
    p99 of the status-to-command time."""
    last = inbox.arrived  # the last status's arrival
    while True:
        signals.check()
        drain(lcm, 1)
        status = inbox.take()
        if status is not None:
            return status
        age = time.perf_counter() - last
        if age > watchdog:
            raise _Stopped("watchdog", f"no status from the robot for {age * 1e3:.1f} ms after "
                           f"t = {t:.3f} s (the watchdog is {watchdog * 1e3:g} ms, "
                           f"{watchdog / period:g} status periods)")
