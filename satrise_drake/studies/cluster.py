"""Runs on Dask: a ``LocalCluster`` started and stopped here, or an existing scheduler.

Each task is one simulation. A worker process keeps the diagrams it built (``Runner``, one per
scenario structure and controller) and reuses them by resetting the Context, since building
a diagram costs far more than a run and pydrake does not give all of its memory back.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.experiment import structure_key
from satrise_drake.assembly.limits import LIMITS, Limits
from satrise_drake.assembly.registry import (
    ControllerSpec,
    SensorSpec,
    controller_spec,
    ensure_registered,
    sensor_spec,
)
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.metrics import within_limits
from satrise_drake.runs.simulate import Runner

# How long a LocalCluster's worker process may take to start (a loaded machine spawns and
# imports slowly) [s].
STARTUP_TIMEOUT_S = 120.0
# How long a client waits to reach an existing scheduler [s].
CONNECT_TIMEOUT_S = 20.0
# A study whose cluster has had no worker this long ends with failed rows [s].
WORKERLESS_TIMEOUT_S = 60.0
# How often a study looks at its tasks and workers [s].
POLL_S = 0.5
# Diagrams a worker process keeps (least recently used dropped first).
RUNNER_CACHE_SIZE = 6
_RUNNERS: OrderedDict = OrderedDict()


@dataclass
class Task:
    """One simulation: a scenario, a controller, and the row fields it is reported with.

    It carries what the worker process needs beyond the shipped package: the specs of its
    controller and sensors (a controller or sensor registered only in the parent runs on the
    workers) and the bounds on effort in force in the parent (``--max-duration``).
    """

    scenario: Scenario
    controller: str
    row: dict
    # Set when the task could not be formed (e.g. a drawn value out of range): the run is
    # then recorded as failed with this message, and ``scenario`` is the base.
    error: str = ""
    specs: tuple = ()
    limits: Limits | None = None

    def __post_init__(self):
        if not self.specs:
            self.specs = _specs_of(self.scenario, self.controller)
        if self.limits is None:
            self.limits = Limits(**vars(LIMITS))


def _specs_of(scenario: Scenario, controller: str) -> tuple[ControllerSpec | SensorSpec, ...]:
    """The specs a worker needs for ``scenario``: its sensors', and its controllers' (the
    task's and those whose blocks it holds)."""
    specs = [sensor_spec(name) for name in scenario.sensors]
    for name in dict.fromkeys([*scenario.controllers, controller]):
        try:
            specs.append(controller_spec(name))
        except ValueError:
            pass  # an unknown controller: the run fails with that message
    return tuple(specs)


def _runner(scenario: Scenario, controller: str):
    key = structure_key(scenario, controller)
    if key in _RUNNERS:
        _RUNNERS.move_to_end(key)
        return _RUNNERS[key]
    runner = Runner(scenario, controller)
    _RUNNERS[key] = runner
    while len(_RUNNERS) > RUNNER_CACHE_SIZE:
        _RUNNERS.popitem(last=False)
    return runner


class StudyInterrupted(Exception):
    """A study stopped before all its runs finished (an interrupt, a lost cluster): ``rows``
    are the runs that finished, ``total`` how many there were to run."""

    def __init__(self, rows: list[dict], total: int, reason: str):
        super().__init__(reason)
        self.rows, self.total, self.reason = rows, total, reason

    @property
    def missing(self) -> int:
        return self.total - len(self.rows)


def failed_row(task: Task, message: str, wall_time_s: float = 0.0) -> dict:
    """The row of a run that did not happen: the task's fields, status ``failed``, the
    one-line ``message`` and NaN figures."""
    row = dict(task.row)
    row["controller"] = task.controller
    row.update(status="failed", message=message[:300], wall_time_s=wall_time_s)
    row.update(_figures(None, task.scenario))
    return row


def _one_line(error: BaseException) -> str:
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__


def run_task(task: Task) -> dict:
    """Simulates ``task`` in this process and returns its row: the task's fields, then
    ``status`` (``ok``, ``non-finite`` or ``failed``), ``message`` and the summary figures
    (NaN where a run could not form them)."""
    if task.error:
        return failed_row(task, task.error)
    for spec in task.specs:
        ensure_registered(spec)
    vars(LIMITS).update(vars(task.limits))
    start = time.perf_counter()
    try:
        run = _runner(task.scenario, task.controller).run(task.scenario)
    except Exception as error:  # noqa: BLE001 (recorded in the table; the sweep goes on)
        lines = str(error).strip().splitlines() or [type(error).__name__]
        return failed_row(task, lines[0], time.perf_counter() - start)
    row = dict(task.row)
    row["controller"] = task.controller
    s = run.summary
    row.update(status="ok" if s.all_finite else "non-finite", message=run.failure or "",
               wall_time_s=s.wall_time_s)
    row.update(_figures(s, task.scenario))
    return row


def _figures(summary, scenario: Scenario) -> dict:
    """Summary figures as flat columns ``name[i]``."""
    n = scenario.num_joints
    out = {}
    for name in ("rms_error_deg", "rms_torque_nm", "max_abs_torque_nm", "final_abs_error_deg"):
        values = getattr(summary, name) if summary is not None else [math.nan] * n
        for i, v in enumerate(values):
            out[f"{name}[{i}]"] = math.nan if v is None else float(v)
    errors = [out[f"rms_error_deg[{i}]"] for i in range(n)]
    out["rms_error_sum_deg"] = float(np.sum(errors))
    out["within_limits"] = summary is not None and within_limits(summary.max_abs_torque_nm,
                                                                 scenario.actuator_limits_nm)
    return out


@contextlib.contextmanager
def _quiet_dask():
    """Dask's own loggers at CRITICAL for the block: a worker that dies is a failed row, and
    its tracebacks are not the command's output."""
    loggers = [logging.getLogger(name) for name in ("distributed", "tornado")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A ``dask.distributed.Client``: on ``scheduler`` (``tcp://host:port``) if given, else
    on a ``LocalCluster`` of ``workers`` processes (default: one per core) with one thread
    each, listening on the loopback interface only, started here and stopped
    on exit.

    Raises:
        ValueError: one line: the extra is missing, the scheduler does not answer as a Dask
            scheduler, or the LocalCluster does not start.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("the studies need dask.distributed: pip install "
                         "'satrise-drake[studies]'") from None
    with _quiet_dask():
        if scheduler:
            try:
                client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S:g}s")
            except (Exception, MemoryError) as error:  # noqa: BLE001 (any answer but Dask's)
                raise ValueError(f"cannot use the Dask scheduler {scheduler!r}: "
                                 f"{_one_line(error)[:160]} (is it a running Dask scheduler, "
                                 "tcp://host:port?)") from None
            try:
                yield client
            finally:
                client.close()
            return
        count = workers or os.cpu_count() or 1
        try:
            # Everything on the loopback interface: the scheduler, the workers and the
            # scheduler's HTTP server (a free port: no clash with another cluster's).
            cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                   silence_logs=logging.CRITICAL,
                                   death_timeout=STARTUP_TIMEOUT_S)
        except (RuntimeError, OSError, TimeoutError) as error:
            raise ValueError(f"the Dask LocalCluster of {count} workers did not start: "
                             f"{_one_line(error)} (a worker process that dies or does not "
                             f"start within {STARTUP_TIMEOUT_S:g} s; --scheduler uses a running "
                             "cluster)") from None
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
            cluster.close()


def run_tasks(client, tasks: list[Task],
              progress: Callable[[int, int], None] | None = None, *,
              workerless_timeout_s: float | None = None) -> list[dict]:
    """Runs ``tasks`` on ``client``; their rows in task order. ``progress(done, total)`` is
    called as each finishes.

    A task whose worker died (Dask retries it on another worker, and gives up with
    ``KilledWorker`` after ``distributed.scheduler.allowed-failures`` deaths, 3 by default)
    or that could not run at all becomes a ``failed`` row with the reason; the others go on.
    When the cluster has had no worker for ``workerless_timeout_s`` (default
    ``WORKERLESS_TIMEOUT_S``: workers killed as they come back, whose nannies stop restarting
    them), the tasks not finished become failed rows saying so, and the study ends.

    Raises:
        StudyInterrupted: the study stopped (an interrupt, the cluster lost) before every
            task finished; it holds the rows that did, in task order.
    """
    from dask.distributed import wait

    timeout = WORKERLESS_TIMEOUT_S if workerless_timeout_s is None else workerless_timeout_s
    rows: list[dict | None] = [None] * len(tasks)
    futures = []
    try:
        with _quiet_dask():
            futures = client.map(run_task, tasks, pure=False)
            pending = dict(enumerate(futures))
            if progress:
                progress(0, len(tasks))
            workerless_since = None
            while pending:
                try:
                    done, _ = wait(list(pending.values()), timeout=POLL_S,
                                   return_when="FIRST_COMPLETED")
                except TimeoutError:  # nothing finished within POLL_S
                    done = set()
                for i, future in list(pending.items()):
                    if future not in done:
                        continue
                    del pending[i]
                    try:
                        rows[i] = future.result()
                    except Exception as error:  # noqa: BLE001 (a dead worker: a failed row)
                        rows[i] = failed_row(tasks[i],
                                             f"the run's worker failed: {_one_line(error)}")
                    if progress:
                        progress(len(tasks) - len(pending), len(tasks))
                if done or not pending:
                    workerless_since = None
                    continue
                if _workers(client):
                    workerless_since = None
                elif workerless_since is None:
                    workerless_since = time.monotonic()
                elif time.monotonic() - workerless_since > timeout:
                    message = (f"no Dask worker alive for {timeout:g} s (the workers died as "
                               "they started); the run never finished")
                    for i in pending:
                        rows[i] = failed_row(tasks[i], message)
                    client.cancel(list(pending.values()))
                    break
    except BaseException as error:
        with contextlib.suppress(Exception):
            client.cancel(futures)
        reason = "interrupted" if isinstance(error, KeyboardInterrupt) else _one_line(error)
        raise StudyInterrupted([row for row in rows if row is not None], len(tasks),
                               reason) from error
    return rows


def _workers(client) -> int:
    try:
        return len(client.scheduler_info()["workers"])
    except Exception:  # noqa: BLE001 (a scheduler that went away has no workers)
        return 0
