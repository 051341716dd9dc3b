"""The controller side's samples, one per status: shared by a driven run (``runs.drive``)
and its replay from an LCM log (``runs.replay``), so both compute the same commands.

A sample is the law's own sampled update (the handler its periodic event calls in
``simulate``), run on demand as Drake's forced event (``ExecuteForcedEvents``): the same
numbers as a Simulator advanced over the period, in about a quarter less time (no integrator
steps). When statuses were missed (the robot's clock jumped more than one period), the law
samples once per period of the gap on the newest measurement, as the Simulator would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.drive import DriveController
from satrise_drake.assembly.driver_messages import Status
from satrise_drake.assembly.registry import controller_spec
from satrise_drake.runs.run import Run
from satrise_drake.runs.simulate import summarize

# The arrays of a driven run's log (``log.npz``), each one row per sample.
LOGGED = ("q", "qdot", "q_desired", "qdot_desired", "u", "tau", "tau_applied")


class ClockWentBack(ValueError):
    """A status older than the one before it: a restarted robot is a new run."""


class Sampler:
    """Samples ``side`` (``assembly.drive``) at each status, for at most ``samples``
    statuses, and keeps the log."""

    def __init__(self, side: DriveController, samples: int):
        self.side, self.n, self.period = side, side.num_joints, side.period_s
        diagram = self._diagram = side.diagram
        self.context = diagram.CreateDefaultContext()
        self._estimated = diagram.GetInputPort("estimated_state")
        self._torque = diagram.GetOutputPort("torque")
        self._control = diagram.GetOutputPort("control")
        self._desired = diagram.GetOutputPort("desired_state")
        self.log = {name: np.full((samples, self.n), np.nan) for name in LOGGED}
        self.t = np.full(samples, np.nan)
        self.k = 0
        self.missed = 0
        self._start_utime = self._previous_utime = None

    def time_of(self, status: Status) -> float:
        """The status's time on the run's clock (from the first status) [s]."""
        start = status.utime if self._start_utime is None else self._start_utime
        return (status.utime - start) * 1e-6

    def torque(self, status: Status) -> list:
        """The torque answering ``status`` (the law sampled at its time; see the module
        docstring), not checked for finiteness.

        Raises:
            ValueError: the status has another joint count.
            ClockWentBack: the status is not newer than the one before.
        """
        n, period, context = self.n, self.period, self.context
        if status.position.size != n or status.velocity.size != n:
            raise ValueError(f"the robot has {status.position.size} joints, the scenario {n}")
        self._estimated.FixValue(context, np.concatenate([status.position, status.velocity]))
        if self._previous_utime is None:
            self._start_utime = status.utime
            context.SetTime(0.0)
            self._diagram.ExecuteInitializationEvents(context)
            gap = 1
        elif status.utime <= self._previous_utime:
            raise ClockWentBack(f"the robot's clock went back (from {self._previous_utime} to "
                                f"{status.utime} us: a restarted robot is a new run)")
        else:
            gap = max(1, round((status.utime - self._previous_utime) * 1e-6 / period))
            self.missed += gap - 1
        self._previous_utime = status.utime
        t = self.time_of(status)
        for j in range(gap - 1, -1, -1):  # the samples of the gap, then the one at t
            context.SetTime(t - j * period)
            self._diagram.ExecuteForcedEvents(context, publish=False)
        return self._torque.Eval(context).tolist()

    def record(self, status: Status, torque) -> None:
        """Logs the sample just taken (after its command went out: this is not on the
        path from status to command)."""
        k, n, log = self.k, self.n, self.log
        desired = self._desired.Eval(self.context)
        self.t[k] = self.time_of(status)
        log["q"][k], log["qdot"][k] = status.position, status.velocity
        log["q_desired"][k], log["qdot_desired"][k] = desired[:n], desired[n:]
        log["u"][k], log["tau"][k] = self._control.Eval(self.context), torque
        log["tau_applied"][k] = status.torque_measured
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


def finite(values) -> bool:
    """All of ``values`` finite (numpy's test costs 15 us on a few values)."""
    return all(map(math.isfinite, values))
