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

from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.metrics import within_limits

# Diagrams a worker process keeps (least recently used dropped first).
RUNNER_CACHE_SIZE = 6
_RUNNERS: OrderedDict = OrderedDict()


@dataclass
class Task:
    """One simulation: a scenario, a controller, and the row fields it is reported with."""

    scenario: Scenario
    controller: str
    row: dict
    # Set when the task could not be formed (e.g. a drawn value out of range): the run is
    # then recorded as failed with this message, and ``scenario`` is the base.
    error: str = ""


def _runner(scenario: Scenario, controller: str):
    from satrise_drake.assembly.experiment import structure_key
    from satrise_drake.runs.simulate import Runner

    key = structure_key(scenario, controller)
    if key in _RUNNERS:
        _RUNNERS.move_to_end(key)
        return _RUNNERS[key]
    runner = Runner(scenario, controller)
    _RUNNERS[key] = runner
    while len(_RUNNERS) > RUNNER_CACHE_SIZE:
        _RUNNERS.popitem(last=False)
    return runner


def run_task(task: Task) -> dict:
    """Simulates ``task`` in this process and returns its row: the task's fields, then
    ``status`` (``ok``, ``non-finite`` or ``failed``), ``message`` and the summary figures
    (NaN where a run could not form them)."""
    row = dict(task.row)
    row["controller"] = task.controller
    start = time.perf_counter()
    if task.error:
        row.update(status="failed", message=task.error, wall_time_s=0.0)
        row.update(_figures(None, task.scenario))
        return row
    try:
        run = _runner(task.scenario, task.controller).run(task.scenario)
    except Exception as error:  # noqa: BLE001 (recorded in the table; the sweep goes on)
        lines = str(error).strip().splitlines() or [type(error).__name__]
        row.update(status="failed", message=lines[0][:300], wall_time_s=time.perf_counter() - start)
        row.update(_figures(None, task.scenario))
        return row
    s = run.summary
    row.update(status="ok" if s.all_finite else "non-finite", message=run.failure or "",
               wall_time_s=s.wall_time_s)
    row.update(_figures(s, task.scenario))
    return row


def _figures(summary, scenario: Scenario) -> dict:
    """Summary figures as flat columns ``name[i]``."""
    n = len(scenario.initial_position_deg)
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
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A ``dask.distributed.Client``: on ``scheduler`` (``tcp://host:port``) if given, else
    on a ``LocalCluster`` of ``workers`` processes (default: one per core) with one thread
    each, started here and stopped on exit."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("the studies need dask.distributed: pip install "
                         "'satrise-drake[studies]'") from None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as error:
            raise ValueError(f"cannot reach the Dask scheduler {scheduler!r}: "
                             f"{str(error).splitlines()[0] if str(error) else type(error).__name__}"
                             ) from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=":0", silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_tasks(client, tasks: list[Task],
              progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Runs ``tasks`` on ``client``; their rows in task order. ``progress(done, total)`` is
    called as each finishes."""
    from dask.distributed import as_completed

    futures = client.map(run_task, tasks, pure=False)
    index = {future.key: i for i, future in enumerate(futures)}
    rows: list[dict | None] = [None] * len(tasks)
    if progress:
        progress(0, len(tasks))
    for done, future in enumerate(as_completed(futures), start=1):
        rows[index[future.key]] = future.result()
        if progress:
            progress(done, len(tasks))
    return rows
