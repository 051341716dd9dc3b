"""The zoo: published arms, each a shipped scenario, each designed from its own model and run.

Every arm of ``ZOO`` is a scenario file of ``models/`` naming a description of the
``example-robot-data`` package as published (unedited; the joints that are not the arm's
locked in the scenario). ``zoo_row`` takes the scenario without its saturated RISE gains
(what a user starts from), has ``design`` propose them (with its margins check), and runs the
proposal twice, in continuous time (the witness loop) and sampled at ``SAMPLED_PERIOD_S``,
for the scenario's duration. An arm meets the zoo's figures when both runs stay finite,
inside the effort, position and speed limits, and track: every joint's steady-state RMS
error below ``CONTINUOUS_RMS_DEG`` and ``SAMPLED_RMS_DEG``. An arm that does not stays in
the table with its reason, measured (a refusal's line, or the figure it missed).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.registry import DEFAULT_CONTROLLER
from satrise_drake.assembly.scenario import apply_overrides, load_scenario
from satrise_drake.runs.design import DesignSettings, design
from satrise_drake.runs.integration import arm_stiffness
from satrise_drake.runs.simulate import simulate

# The published arms, in the table's order.
ZOO = ("panda", "ur3", "ur5", "ur10", "kinova", "z1", "so100", "talos-left-arm",
       "baxter-left-arm", "tiago-arm", "xarm7")
# The figures an arm meets: steady-state RMS error per joint [deg].
CONTINUOUS_RMS_DEG = 0.01
SAMPLED_RMS_DEG = 0.05
# The sampled loop's period [s] (1 kHz).
SAMPLED_PERIOD_S = 1e-3


@dataclass
class LoopFigures:
    """One run of a zoo arm's designed loop."""

    control_period_s: float
    rms_error_deg: list[float]
    # max over joints of max |tau_i| / the effort limit used.
    torque_over_limit: float
    limits_crossed: list[str]
    all_finite: bool
    real_time_factor: float
    wall_time_s: float
    integration: dict
    failure: str | None = None


@dataclass
class ZooRow:
    """One arm of the zoo (``zoo_row``)."""

    arm: str
    model: str
    joints: int
    joint_names: list[str] = field(default_factory=list)
    # The description's joint damping [N m s/rad] per joint.
    damping: list[float] = field(default_factory=list)
    # The fastest viscous mode's time constant [s] and its joint (``runs.integration``).
    viscous_time_constant_s: float = math.inf
    viscous_joint: str = ""
    design_time_s: float = math.nan
    # The diagram's worst phase margin over the joints and operating points [deg].
    worst_phase_margin_deg: float = math.nan
    gamma1: list[float] = field(default_factory=list)
    continuous: LoopFigures | None = None
    sampled: LoopFigures | None = None
    # What the design does not guarantee (its ``unmet``, the region of attraction left out).
    unmet: list[str] = field(default_factory=list)
    # "meets", or why not (one line each).
    status: list[str] = field(default_factory=list)
    model_notes: list[str] = field(default_factory=list)

    @property
    def meets(self) -> bool:
        return self.status == ["meets"]


def _figures(run, scenario) -> LoopFigures:
    s = run.summary
    limits = np.asarray(scenario.actuator_limits_nm, dtype=float)
    torque = np.asarray(s.max_abs_torque_nm, dtype=float)
    return LoopFigures(control_period_s=scenario.control_period_s,
                       rms_error_deg=list(s.rms_error_deg),
                       torque_over_limit=float(np.max(torque / limits)),
                       limits_crossed=list(s.limits_crossed), all_finite=s.all_finite,
                       real_time_factor=s.real_time_factor, wall_time_s=s.wall_time_s,
                       integration=dict(s.integration), failure=run.failure)


def _status(figures: LoopFigures, target: float, label: str) -> list[str]:
    problems = []
    if not figures.all_finite:
        problems.append(f"{label}: {figures.failure or 'a signal went non-finite'}")
        return problems
    if figures.limits_crossed:
        problems.append(f"{label}: {figures.limits_crossed[0]}")
    if figures.torque_over_limit > 1.0 + 1e-9:
        problems.append(f"{label}: torque {figures.torque_over_limit:.3g} of its limit")
    worst = max(figures.rms_error_deg)
    if not worst < target:
        problems.append(f"{label}: steady-state RMS error {worst:.3g} deg, not below "
                        f"{target:g} deg")
    return problems


def zoo_row(arm: str, *, margin_points: int = 3, duration_s: float | None = None) -> ZooRow:
    """Designs and runs one zoo arm (see the module docstring); a refusal on the way is the
    row's status, not an exception."""
    scenario = load_scenario(arm)
    facts = scenario.model_facts()
    row = ZooRow(arm=arm, model=scenario.model, joints=facts.num_joints,
                 joint_names=list(facts.joint_names), damping=list(facts.damping),
                 model_notes=list(facts.notes))
    stiffness = arm_stiffness(scenario)
    row.viscous_time_constant_s, row.viscous_joint = stiffness.time_constant_s, stiffness.joint
    blank = apply_overrides(scenario, {"controllers": {DEFAULT_CONTROLLER: None}})
    start = time.perf_counter()
    try:
        proposal = design(blank, DesignSettings(margin_points=margin_points))
    except ValueError as error:
        row.status = [f"design refused: {error}"]
        return row
    row.design_time_s = time.perf_counter() - start
    row.gamma1 = list(proposal.gains.gamma1)
    row.unmet = [line for line in proposal.unmet if "rho" not in line]
    if proposal.diagram_phase_margin_deg is not None:
        row.worst_phase_margin_deg = float(min(proposal.diagram_phase_margin_deg))
    status = []
    for period, target, label in ((0.0, CONTINUOUS_RMS_DEG, "continuous"),
                                  (SAMPLED_PERIOD_S, SAMPLED_RMS_DEG, "sampled")):
        loop = copy.deepcopy(proposal.scenario)
        loop.control_period_s = period
        if duration_s is not None:
            loop = loop.with_run_window(duration_s, min(loop.steady_state_from_s,
                                                        0.5 * duration_s))
        try:
            figures = _figures(simulate(loop), loop)
        except ValueError as error:
            status.append(f"{label}: refused: {error}")
            continue
        setattr(row, label, figures)
        status += _status(figures, target, label)
    row.status = status or ["meets"]
    return row


def run_zoo(arms=ZOO, *, margin_points: int = 3, duration_s: float | None = None,
            progress=None) -> list[ZooRow]:
    """``zoo_row`` of each arm, in turn (one process: the design times are comparable);
    ``progress(done, total)`` after each."""
    rows = []
    for k, arm in enumerate(arms):
        rows.append(zoo_row(arm, margin_points=margin_points, duration_s=duration_s))
        if progress is not None:
            progress(k + 1, len(arms))
    return rows
