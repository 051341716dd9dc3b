"""drive(scenario, controller) -> DriveResult: a registered controller, sampled, driving a
robot over Drake's driver messages in wall-clock time, paced by the robot's status.

Each status (``assembly.driver_messages``) is one sample: its measured positions and
estimated velocities become the law's ``estimated_state``, the controller side's diagram
(``assembly.drive``) samples at the status's time (the robot's clock, counted from its first
status), and the torque ``M_hat(q) u (+ g_hat(q))`` goes back as a command answering that
status. Nothing here keeps time of its own: a late status is a late sample.

The sample is the law's own sampled update (the handler its periodic event calls in
``simulate``), run on demand as Drake's forced event (``ExecuteForcedEvents``): the same
numbers as a Simulator advanced over the period, for about a third less time per sample
(no integrator steps). When statuses were missed (the robot's clock jumped more than one
period), the law samples once per period of the gap on the newest measurement, as the
Simulator would.

Safety: a torque that is not finite is never sent (zero torque is, and the run stops);
with no status for ``watchdog_s`` the run sends zero torque and stops (``RobotLost``); an
interrupt sends zero torque before it ends the run.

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
from pydrake.lcm import DrakeLcm

from satrise_drake.assembly.drive import build_drive_controller
from satrise_drake.assembly.driver_messages import (
    DEFAULT_LCM_URL,
    DriverChannels,
    Inbox,
    decode_status,
    drain,
    encode_command,
)
from satrise_drake.assembly.registry import controller_spec
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.realtime import collector_paused
from satrise_drake.runs.run import Run
from satrise_drake.runs.simulate import summarize

# Without a status for this many control periods, the controller stops.
WATCHDOG_PERIODS = 20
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
class Timing:
    """Per sample [s] (arrays over the samples, the first sample's period NaN) and counts."""

    status_period_s: np.ndarray
    status_to_command_s: np.ndarray
    compute_s: np.ndarray
    # Statuses the robot published that this side never processed.
    missed: int
    period_s: float

    def summary(self) -> dict:
        def stats(values):
            values = values[np.isfinite(values)]
            if not values.size:
                return {"median": None, "p99": None, "max": None}
            return {"median": float(np.median(values)), "p99": float(np.quantile(values, 0.99)),
                    "max": float(np.max(values))}
        late = int(np.sum(self.status_to_command_s > self.period_s))
        return {"samples": int(self.compute_s.size), "period_s": self.period_s,
                "status_period_s": stats(self.status_period_s),
                "status_to_command_s": stats(self.status_to_command_s),
                "compute_s": stats(self.compute_s), "missed_statuses": self.missed,
                "late_samples": late}


@dataclass
class DriveResult:
    run: Run
    timing: Timing


def drive(scenario: Scenario, controller: str, settings: DriveSettings | None = None, *,
          duration_s: float | None = None, progress=None) -> DriveResult:
    """Drives the robot of ``settings`` (see the module docstring) with ``controller`` on
    ``scenario`` for ``duration_s`` of the robot's clock (default the scenario's).

    Raises:
        ValueError: one line: a continuous scenario, a controller that does not apply, a
            robot of another joint count, a bad LCM URL.
        RobotLost: no first status within the startup timeout, the watchdog, a non-finite
            torque (zero torque was sent).
        KeyboardInterrupt: after sending zero torque.
    """
    settings = settings or DriveSettings()
    side = build_drive_controller(scenario, controller)
    s, n, period = side.scenario, side.num_joints, side.period_s
    duration = s.duration_s if duration_s is None else float(duration_s)
    watchdog = WATCHDOG_PERIODS * period if settings.watchdog_s is None else settings.watchdog_s
    if not (math.isfinite(watchdog) and watchdog >= period):
        raise ValueError(f"the watchdog must be at least one period ({period:g} s); got "
                         f"{watchdog}")
    lcm = _open(settings.lcm_url)
    record = _open(f"file://{settings.lcm_log}?mode=w") if settings.lcm_log else None
    inbox = Inbox(lcm, settings.channels.status)
    diagram = side.diagram
    context = diagram.CreateDefaultContext()
    estimated = diagram.GetInputPort("estimated_state")
    torque_port, control_port = diagram.GetOutputPort("torque"), diagram.GetOutputPort("control")
    desired_port = diagram.GetOutputPort("desired_state")

    def send(utime: int, position, torque) -> None:
        data = encode_command(utime, position, torque)
        lcm.Publish(settings.channels.command, data)
        if record is not None:
            record.Publish(settings.channels.command, data)

    with collector_paused():
        first = _wait_first(lcm, inbox, settings)
        samples = int(duration / period) + 2
        log = {name: np.full((samples, n), np.nan) for name in
               ("q", "qdot", "q_desired", "qdot_desired", "u", "tau", "tau_applied")}
        t_log = np.full(samples, np.nan)
        periods, latency, compute = (np.full(samples, np.nan) for _ in range(3))
        start_utime, previous_utime, previous_arrival = first.utime, None, None
        missed, k = 0, 0
        status, data, arrival = first, inbox.data, inbox.arrived
        wall_start = time.perf_counter()
        try:
            while True:
                begin = time.perf_counter()
                if record is not None:
                    record.Publish(settings.channels.status, data)
                if status.position.size != n:
                    raise ValueError(f"the robot has {status.position.size} joints, the scenario "
                                     f"{n}")
                t = (status.utime - start_utime) * 1e-6
                estimated.FixValue(context, np.concatenate([status.position, status.velocity]))
                if previous_utime is None:
                    context.SetTime(0.0)
                    diagram.ExecuteInitializationEvents(context)
                    gap = 1
                elif status.utime <= previous_utime:
                    send(status.utime, status.position, np.zeros(n))
                    raise RobotLost(f"the robot's clock went back (from {previous_utime} to "
                                    f"{status.utime} us: a restarted robot is a new run); sent "
                                    "zero torque and stopped")
                else:
                    gap = max(1, round((status.utime - previous_utime) * 1e-6 / period))
                    missed += gap - 1
                    periods[k] = arrival - previous_arrival
                for j in range(gap - 1, -1, -1):  # the samples of the gap, then the one at t
                    context.SetTime(t - j * period)
                    diagram.ExecuteForcedEvents(context, publish=False)
                tau = torque_port.Eval(context)
                if not np.all(np.isfinite(tau)):
                    send(status.utime, status.position, np.zeros(n))
                    raise RobotLost(f"the controller's torque went non-finite at t = {t:.3f} s; "
                                    "sent zero torque and stopped")
                send(status.utime, status.position, tau)
                sent = time.perf_counter()
                latency[k], compute[k] = sent - arrival, sent - begin
                desired = desired_port.Eval(context)
                t_log[k] = t
                log["q"][k], log["qdot"][k] = status.position, status.velocity
                log["q_desired"][k], log["qdot_desired"][k] = desired[:n], desired[n:]
                log["u"][k], log["tau"][k] = control_port.Eval(context), tau
                log["tau_applied"][k] = status.torque_measured
                previous_utime, previous_arrival = status.utime, arrival
                k += 1
                if progress is not None and k % 250 == 0:
                    progress(t, duration)
                if t >= duration - 0.5 * period or k >= samples:
                    break
                data = _wait_next(lcm, inbox, watchdog, t, period, send, status)
                arrival, status = inbox.arrived, decode_status(data)
        except KeyboardInterrupt:
            send(status.utime, status.position, np.zeros(n))
            raise
        finally:
            record = None  # the log file is closed with its LCM
    wall = time.perf_counter() - wall_start
    t_run = t_log[:k]
    arrays = {name: values[:k] for name, values in log.items()}
    arrays["e1"] = arrays["q_desired"] - arrays["q"]
    spec = controller_spec(controller)
    law_context = side.law.GetMyContextFromRoot(context)
    switches = spec.switch_counts(side.law, law_context) if spec.switch_counts else None
    summary, failure = summarize(s, controller, t_run, arrays, float(t_run[-1]), wall,
                                 switches, None)
    run = Run(summary=summary, t=t_run, arrays=arrays,
              stats={"samples": k, "missed_statuses": missed}, failure=failure)
    return DriveResult(run, Timing(periods[:k], latency[:k], compute[:k], missed, period))


def _open(url: str) -> DrakeLcm:
    try:
        return DrakeLcm(url)
    except RuntimeError as error:
        raise ValueError(f"cannot open LCM at {url!r}: "
                         f"{str(error).strip().splitlines()[0]}") from None


def _wait_first(lcm, inbox: Inbox, settings: DriveSettings):
    deadline = time.perf_counter() + settings.startup_timeout_s
    while inbox.count == 0:
        if time.perf_counter() > deadline:
            raise RobotLost(f"no status from the robot on {settings.lcm_url} channel "
                            f"{settings.channels.status!r} within {settings.startup_timeout_s:g} s")
        lcm.HandleSubscriptions(10)
    return decode_status(inbox.take())


def _wait_next(lcm, inbox: Inbox, watchdog: float, t: float, period: float, send,
               status) -> bytes:
    """The next status's bytes (the newest, if several came); past the watchdog, zero
    torque is sent and ``RobotLost`` raised.

    It polls without sleeping, one core's worth: a process woken by the socket, or by a
    timer shortly before the status is due, answered later and less regularly on the
    2-core machine this was measured on (``docs/lab.md``)."""
    last = inbox.arrived
    while True:
        drain(lcm, 0)
        data = inbox.take()
        if data is not None:
            return data
        age = time.perf_counter() - last
        if age > watchdog:
            send(status.utime, status.position, np.zeros(len(status.position)))
            raise RobotLost(f"no status from the robot for {age * 1e3:.1f} ms after t = "
                            f"{t:.3f} s (the watchdog is {watchdog * 1e3:g} ms, "
                            f"{watchdog / period:g} periods); sent zero torque and stopped")
