"""``satrise-drake region``: the empirical region of attraction over initial offsets.

Theorem 1 is local: the region of attraction depends on the gains and, under input limits,
cannot be enlarged at will (footnote 6). This maps it: a grid of initial offsets
``q(0) - q_d(0)`` per joint, each run classified as converged when it finished and every
joint's steady-state RMS error is below a threshold.
"""

import copy

import numpy as np

from satrise_drake.assembly.limits import check_runs
from satrise_drake.assembly.scenario import Scenario, validate_scenario
from satrise_drake.studies.cluster import StudyInterrupted, Task, run_tasks
from satrise_drake.systems.trajectory import DesiredTrajectory

# The map is a plane: one axis per joint.
REGION_JOINTS = 2


def offsets_grid(span_turns: float, points: int) -> np.ndarray:
    """``points`` offsets from ``-span`` to ``+span`` turns, in degrees."""
    if points < 2:
        raise ValueError(f"the region grid needs at least 2 points per joint; got {points}")
    if not span_turns > 0:
        raise ValueError(f"the region span must be positive; got {span_turns} turns")
    return np.linspace(-360.0 * span_turns, 360.0 * span_turns, points)


def initial_offset_deg(scenario: Scenario) -> np.ndarray:
    """The scenario's own initial offset ``q(0) - q_d(0)`` [deg] (the paper's: (360, -180))."""
    q_d0 = np.degrees(DesiredTrajectory(scenario.trajectory).state(0.0))
    n = scenario.num_joints
    return np.asarray(scenario.initial_position_deg, dtype=float) - q_d0[:n]


def region_tasks(scenario: Scenario, controller: str, offsets_deg: np.ndarray,
                 duration_s: float | None = None, steady_state_from_s: float | None = None,
                 switch_resolution_s: float | None = None) -> list[Task]:
    """One task per ``(offset_1, offset_2)`` of the grid (two joints)."""
    if scenario.num_joints != REGION_JOINTS:
        raise ValueError(f"the region map is drawn for {REGION_JOINTS} joints (a plane of "
                         f"initial offsets); the model has {scenario.num_joints}")
    q_d0 = np.asarray(scenario.initial_position_deg, dtype=float) - initial_offset_deg(scenario)
    base = scenario.with_run_window(duration_s, steady_state_from_s)
    if switch_resolution_s:
        base.simulation.switch_resolution_s = switch_resolution_s
    validate_scenario(base)
    tasks = []
    for i, d1 in enumerate(offsets_deg):
        for j, d2 in enumerate(offsets_deg):
            s = copy.deepcopy(base)
            s.initial_position_deg = [float(q_d0[0] + d1), float(q_d0[1] + d2)]
            s.initial_velocity_deg_s = [0.0, 0.0]
            tasks.append(Task(s, controller, {"i": i, "j": j, "offset_deg[0]": float(d1),
                                              "offset_deg[1]": float(d2)}))
    return tasks


def classify(rows: list[dict], threshold_deg: float) -> list[dict]:
    """Adds ``converged`` to each row: finished, and every joint's steady-state RMS error
    below ``threshold_deg``."""
    for row in rows:
        errors = [v for k, v in row.items() if k.startswith("rms_error_deg[")]
        row["converged"] = bool(row["status"] == "ok" and all(np.isfinite(errors))
                                and max(errors) < threshold_deg)
    return rows


def region(scenario: Scenario, controller: str, client, *, span_turns: float = 2.0,
           points: int = 9, threshold_deg: float = 1.0, duration_s: float | None = None,
           steady_state_from_s: float | None = None, switch_resolution_s: float | None = None,
           progress=None) -> list[dict]:
    """The classified grid of ``controller`` on ``scenario`` (rows in grid order)."""
    if not threshold_deg > 0:
        raise ValueError(f"the convergence threshold must be positive; got {threshold_deg} deg")
    check_runs(points * points, "the region map")
    tasks = region_tasks(scenario, controller, offsets_grid(span_turns, points), duration_s,
                         steady_state_from_s, switch_resolution_s)
    try:
        return classify(run_tasks(client, tasks, progress), threshold_deg)
    except StudyInterrupted as stop:  # classify what finished
        stop.rows = classify(stop.rows, threshold_deg)
        raise
