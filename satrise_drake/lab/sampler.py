"""The controller side's samples, one per status: shared by a driven run (``lab.drive``),
its replay from an LCM log (``lab.replay``) and the lockstep run (``lab.lockstep``), so all
compute the same commands.

A sample is the law's own sampled update (the handler its periodic event calls in
``simulate``), run on demand as Drake's forced event (``ExecuteForcedEvents``): the same
numbers as a Simulator advanced over the period, in about a quarter less time (no integrator
steps). The law samples once per control period of the time since the previous status, on
the newest measurement, as the Simulator would: once per status when the driver reports
every control period, five times for statuses every 5 ms on a 1 ms law (expected, not
missed); a status is *missed* when the gap is more than one status period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.registry import controller_spec
from satrise_drake.lab.controller_side import DriveController
from satrise_drake.runs.run import Run
from satrise_drake.runs.simulate import summarize

# The arrays of a driven run's log (``log.npz``), each one row per sample.
LOGGED = ("q", "qdot", "q_desired", "qdot_desired", "u", "tau", "tau_applied")


class ClockWentBack(ValueError):
    """A status older than the one before it (a restarted robot is a new run), or one whose
    clock jumped ahead by more than a run can have waited for it."""

# The longest jump of the robot's clock between two statuses a sampler follows [s] (drive
# adds the wall time between them): the law samples once per control period of the jump, so
# a clock that jumps by days is a stop, not millions of samples.
MAX_GAP_S = 1.0


class Sampler:
    """Samples ``side`` (``lab.controller_side``) at each status, for at most ``samples``
    statuses, and keeps the log."""

    def __init__(self, side: DriveController, samples: int, max_gap_s: float = MAX_GAP_S):
        self.side, self.n, self.period = side, side.num_joints, side.period_s
        self.status_period = side.status_period_s
        diagram = self._diagram = side.diagram
        self.messages = side.messages
        self.context = diagram.CreateDefaultContext()
        self._status = diagram.GetInputPort("status")
        self._time = (diagram.GetInputPort("command_time")
                      if diagram.HasInputPort("command_time") else None)
        self._command = diagram.GetOutputPort("command")
        self._torque = diagram.GetOutputPort("torque")
        self._control = diagram.GetOutputPort("control")
        self._desired = diagram.GetOutputPort("desired_state")
        self._estimated = diagram.GetOutputPort("estimated_state")
        self._measured = diagram.GetOutputPort("torque_measured")
        self.log = {name: np.full((samples, self.n), np.nan) for name in LOGGED}
        self.t = np.full(samples, np.nan)
        self.k = 0
        self.missed = 0
        self._start_utime = self._previous_utime = None
        self.max_gap_s = max_gap_s

    def time_of(self, utime: int) -> float:
        """A status's time on the run's clock (from the first status) [s]."""
        start = utime if self._start_utime is None else self._start_utime
        return (utime - start) * 1e-6

    def torque(self, status) -> list:
        """The torque answering ``status`` (a checked status message, ``lab.messages``; the
        law sampled at its time, see the module docstring), not checked for finiteness.

        Raises:
            ClockWentBack: the status is not newer than the one before.
        """
        period, context, utime = self.period, self.context, int(status.utime)
        self._status.FixValue(context, self.messages.status_value(status))
        if self._time is not None:  # Drake's sender stamps int(time 1e6): this status's utime
            self._time.FixValue(context, [(utime + 0.5) * 1e-6])
        if self._previous_utime is None:
            self._start_utime = utime
            context.SetTime(0.0)
            self._diagram.ExecuteInitializationEvents(context)
            gap = 1
        elif utime <= self._previous_utime:
            raise ClockWentBack(f"the robot's clock went back (from {self._previous_utime} to "
                                f"{utime} us: a restarted robot is a new run)")
        else:
            elapsed = (utime - self._previous_utime) * 1e-6
            if elapsed > self.max_gap_s:
                raise ClockWentBack(f"the robot's clock jumped {elapsed:.6g} s ahead (from "
                                    f"{self._previous_utime} to {utime} us; at most "
                                    f"{self.max_gap_s:g} s between statuses is followed)")
            gap = max(1, round(elapsed / period))
            self.missed += max(0, round(elapsed / self.status_period) - 1)
        self._previous_utime = utime
        t = self.time_of(utime)
        for j in range(gap - 1, -1, -1):  # the samples of the gap, then the one at t
            context.SetTime(t - j * period)
            self._diagram.ExecuteForcedEvents(context, publish=False)
        return self._torque.Eval(context).tolist()

    def command(self) -> bytes:
        """The command of the sample just taken, as Drake's command sender makes it."""
        return self.messages.command_bytes(self._command.EvalAbstract(self.context))

    def record(self, status, torque) -> None:
        """Logs the sample just taken (after its command went out: this is not on the
        path from status to command)."""
        k, n, log, context = self.k, self.n, self.log, self.context
        desired = self._desired.Eval(context)
        estimated = self._estimated.Eval(context)
        self.t[k] = self.time_of(int(status.utime))
        log["q"][k], log["qdot"][k] = estimated[:n], estimated[n:]
        log["q_desired"][k], log["qdot_desired"][k] = desired[:n], desired[n:]
        log["u"][k], log["tau"][k] = self._control.Eval(context), torque
        log["tau_applied"][k] = self._measured.Eval(context)
        self.k = k + 1

    @property
    def full(self) -> bool:
        return self.k >= self.t.size

    def run(self, wall_s: float, failure: str | None = None) -> Run:
        """The run recorded so far, summarised as ``simulate``'s are."""
        k, side = self.k, self.side
        t = self.t[:k]
        arrays = {name: values[:k] for name, values in self.log.items()}
        arrays["e1"] = arrays["q_desired"] - arrays["q"]
        spec = controller_spec(side.controller_name)
        law_context = side.law.GetMyContextFromRoot(self.context)
        switches = spec.switch_counts(side.law, law_context) if spec.switch_counts else None
        end = float(t[-1]) if k else 0.0
        summary, failure = summarize(side.scenario, side.controller_name, t, arrays, end, wall_s,
                                     switches, failure)
        return Run(summary=summary, t=t, arrays=arrays,
                   stats={"samples": k, "missed_statuses": self.missed}, failure=failure)


@dataclass
class Timing:
    """Per sample [s] (arrays over the samples, the first sample's period NaN) and counts."""

    status_period_s: np.ndarray
    status_to_command_s: np.ndarray
    compute_s: np.ndarray
    # Statuses the robot published that this side never processed.
    missed: int
    # The law's sample period and the period statuses are expected at.
    period_s: float
    expected_status_period_s: float | None = None
    # Datagrams on the status channel refused (not a status of the robot's joints), and the
    # first one: when and why.
    refused_statuses: int = 0
    first_refused: str = ""

    def summary(self) -> dict:
        def stats(values):
            values = values[np.isfinite(values)]
            if not values.size:
                return {"median": None, "p99": None, "max": None}
            return {"median": float(np.median(values)), "p99": float(np.quantile(values, 0.99)),
                    "max": float(np.max(values))}
        status_period = self.expected_status_period_s or self.period_s
        late = int(np.sum(self.status_to_command_s > status_period))
        return {"samples": int(self.compute_s.size), "period_s": self.period_s,
                "expected_status_period_s": status_period,
                "status_period_s": stats(self.status_period_s),
                "status_to_command_s": stats(self.status_to_command_s),
                "compute_s": stats(self.compute_s), "missed_statuses": self.missed,
                "refused_statuses": self.refused_statuses,
                "first_refused_status": self.first_refused or None,
                "late_samples": late}


def finite(values) -> bool:
    """All of ``values`` finite (numpy's test costs 15 us on a few values)."""
    return all(map(math.isfinite, values))
