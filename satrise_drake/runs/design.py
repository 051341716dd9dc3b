"""design(scenario) -> GainDesign: saturated RISE gains proposed for an arm from its model.

1. ``gamma1`` from the torque budget (``assembly.torque_budget``): the largest bound on the
   law's acceleration (11) for which ``sum_j max_q |M_hat_ij(q)| gamma1_j + max_q
   |g_hat_i(q)|`` (footnote 9, with the gravity feedforward) stays within the actuators'
   limits over the trajectory's range, a reserve kept; and on every joint at least
   ``DEMAND_FACTOR`` times what following the trajectory asks of the law, ``max_t |q_d'' -
   h_d|`` (``assembly.disturbance_bounds``: the arm's Coriolis terms, its joint damping, the
   friction, the gravity the feedforward leaves), or the joint would sit at its bound.
2. ``alpha1``, ``alpha2``, ``alpha3``, ``gamma2`` per joint from its linearised loop
   (``systems.gain_design``) with the joint's own viscous pole (the description's damping and
   the friction's viscous part on its inertia): the widest loop with the phase margin asked
   (less the phase of a sampled loop's delay, 1.5 periods) whose ``alpha3`` and ``gamma2``
   meet (24), or a bandwidth per joint.
3. ``beta`` from (24), ``beta gamma1 > zeta_Nd1 + zeta_Nd2 / alpha3``, with the bounds (18)
   taken along the desired trajectory from the model, its joint damping and its friction
   (``assembly.disturbance_bounds``), times ``BETA_FACTOR``.
4. Checks: the sufficient conditions (24) (``check_gain_conditions``; the last one,
   ``4 lambda gamma_b > rho^2(||w(0)||)``, needs ``rho``, which is not known in closed form, so
   it is never claimed), and the loop margins of the scenario's own Drake diagram broken at
   the law's output (``runs.margins``: the plant as simulated, its damping included), against
   the phase margin asked; a joint at its bound ``gamma1`` at an operating point (its loop
   open there) is named.
5. The baselines' fair gains from the proposal (each spec's fair rule), so that a gains file
   runs ``compare`` as it stands.

What could not be guaranteed is listed in ``GainDesign.unmet``; on the paper's arm the
proposal is set beside the paper's gains (``GainDesign.paper``).
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.disturbance_bounds import NdBounds, nd_bounds
from satrise_drake.assembly.experiment import applicable_controllers
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER, controller_spec
from satrise_drake.assembly.scenario import Scenario, validate_scenario
from satrise_drake.assembly.torque_budget import (
    TorqueBudget,
    configuration_range,
    propose_gamma1,
    torque_budget,
)
from satrise_drake.assembly.viscous import viscous_poles
from satrise_drake.runs.integration import check_integrable
from satrise_drake.runs.margins import require_control, scenario_margins
from satrise_drake.systems.gain_conditions import GainConditionReport, check_gain_conditions
from satrise_drake.systems.gain_design import JointDesign, design_joint
from satrise_drake.systems.gains import SaturatedRiseGains
from satrise_drake.systems.per_joint import describe

# beta over its least value of (24).
BETA_FACTOR = 1.25
# beta's least value (a gain must be positive; (24) asks none where N_d is zero).
BETA_MIN = 1e-3
# gamma1 over the acceleration the trajectory asks of the law (``NdBounds.demand``): room for
# the feedback beyond following the trajectory.
DEMAND_FACTOR = 1.5
# The crossovers a design may ask for [rad/s]: a loop slower than 0.1 rad/s tracks nothing in
# a run, one faster than 1e4 rad/s outruns every sampled loop and the margins' frequencies.
CROSSOVER_RANGE_RAD_S = (0.1, 1e4)
# A sampled loop's delay in control periods (the zero-order hold's half period and the
# computation's).
DELAY_PERIODS = 1.5
# The paper's arm (its gains are the paper's; a proposal for it is compared with them).
PAPER_MODEL = "two_link_arm.urdf"


@dataclass
class DesignSettings:
    """What ``design`` aims for."""

    # The phase margin each joint's linear loop should have [deg].
    phase_margin_deg: float = 25.0
    # Per joint, the crossover wanted instead [rad/s]; empty: the widest loop with the phase
    # margin.
    bandwidth_rad_s: list[float] = field(default_factory=list)
    # Meet (24)'s conditions on alpha3 and gamma2 (a narrower loop where they bind).
    conditions: bool = True
    # No joint's loop crosses over above this [rad/s]: a tenth of a 1 kHz loop's rate (its
    # 1.5 ms of delay then costs 9 deg), and a light wrist's gamma1 would otherwise make a
    # loop as fast as its bound allows (and a stiff simulation).
    max_crossover_rad_s: float = 100.0
    # The fraction of each actuator limit kept out of the torque budget.
    torque_reserve: float = 0.05
    # Operating points of the diagram's margins check (0: no check).
    margin_points: int = 3

    def validate(self, n: int) -> DesignSettings:
        if not (0 < self.phase_margin_deg < 80):
            raise ValueError(f"the phase margin must be within (0, 80) deg; got "
                             f"{self.phase_margin_deg}")
        low, high = CROSSOVER_RANGE_RAD_S
        if self.bandwidth_rad_s and (len(self.bandwidth_rad_s) != n or not all(
                math.isfinite(w) and low <= w <= high for w in self.bandwidth_rad_s)):
            raise ValueError(f"the bandwidths must be {n} numbers (one per joint) from {low:g} to "
                             f"{high:g} rad/s; got {describe(self.bandwidth_rad_s)}")
        if not (math.isfinite(self.max_crossover_rad_s)
                and low <= self.max_crossover_rad_s <= high):
            raise ValueError(f"the largest crossover must be from {low:g} to {high:g} rad/s; got "
                             f"{self.max_crossover_rad_s:g}")
        if not 0 <= self.torque_reserve < 1:
            raise ValueError(f"the torque reserve must be within [0, 1); got "
                             f"{self.torque_reserve}")
        if not (isinstance(self.margin_points, int) and 0 <= self.margin_points <= 100):
            raise ValueError(f"the margin points must be a whole number from 0 to 100; got "
                             f"{self.margin_points}")
        return self


@dataclass
class GainDesign:
    """A proposal and its checks (see the module docstring)."""

    scenario: Scenario  # with the proposed gains
    settings: DesignSettings
    gains: SaturatedRiseGains
    joints: list[JointDesign]
    budget: TorqueBudget
    torque_limits_nm: np.ndarray
    # The torque the loop can command at most, sum_j max|M_hat_ij| gamma1_j + max|g_hat_i|.
    torque_bound_nm: np.ndarray
    nd: NdBounds
    conditions: GainConditionReport | None
    # The diagram's worst phase margin per joint over the operating points (None: not run).
    diagram_phase_margin_deg: list[float] | None
    # The baselines' blocks from their fair rules.
    fair: dict[str, object]
    # What the proposal does not guarantee, one line each.
    unmet: list[str]
    # On the paper's arm: rows comparing the proposal with the paper's gains.
    paper: list[dict] | None = None
    # What the design chose that a reader should know (a gamma1 below its budget).
    notes: list[str] = field(default_factory=list)
    # The joints' names (the model's), in the order of every per-joint list.
    joint_names: list[str] = field(default_factory=list)
    # Per joint, the operating points of the margins check [s] where the law sat at its
    # bound (None: not run).
    saturated_at_s: list[list[float]] | None = None
    # Per joint, the gamma1 an even share of the torque budget gives.
    budget_gamma1: np.ndarray | None = None
    # Per joint, the viscous pole of its loop [1/s] (``viscous_poles``).
    viscous_pole_per_s: list[float] = field(default_factory=list)

    def gains_document(self) -> dict:
        """The gains file: controller name -> block (``simulate --gains``)."""
        block = copy.deepcopy(self.scenario.controllers[DEFAULT_CONTROLLER])
        return {DEFAULT_CONTROLLER: block, **self.fair}


def design(scenario: Scenario, settings: DesignSettings | None = None, *,
           progress=None) -> GainDesign:
    """Proposes saturated RISE gains for ``scenario``'s arm (see the module docstring). The
    scenario's own saturated RISE block needs no gains (or may hold another arm's): the
    design starts from the arm.

    Raises:
        ValueError: one line: bad settings, an arm whose gravity leaves no torque, or a
            trajectory that asks more of the law than the torque limits give.
    """
    require_control("design")
    s = validate_scenario(scenario)
    n = s.num_joints
    names = list(s.model_facts().joint_names)
    settings = copy.deepcopy(settings or DesignSettings()).validate(n)
    check_integrable(s)
    limits = np.asarray(s.torque_limits_nm, dtype=float)
    budget = torque_budget(s, configuration_range(s).points)
    bounds = nd_bounds(s)
    floors = DEMAND_FACTOR * bounds.demand
    poles = viscous_poles(s)
    delay = DELAY_PERIODS * s.control_period_s
    budget_gamma1 = propose_gamma1(budget, limits, reserve=settings.torque_reserve,
                                   names=names)
    fixed: dict[int, float] = {}
    notes = []
    for _ in range(2 * n + 1):
        # The free joints share the budget at a common scale. A joint whose loop speed caps
        # its gamma1 keeps the cap, and the others share what it leaves; then a joint below
        # what its trajectory asks is raised to that, and the others share the rest.
        gamma1 = propose_gamma1(budget, limits, reserve=settings.torque_reserve, fixed=fixed,
                                names=names)
        if np.any(gamma1 <= 0):  # the joints fixed so far leave the others nothing
            _check_room(np.maximum(gamma1, floors), budget, limits, settings.torque_reserve,
                        floors, names, s)
            raise ValueError("the torque limits leave the joints no gamma1 after the ones "
                             "their trajectory or their loop speed fixes; slow the trajectory "
                             "or raise the limits")
        joints = [_design_joint(names[i], float(g1), settings, delay, float(poles[i]),
                                float(floors[i]),
                                settings.bandwidth_rad_s[i] if settings.bandwidth_rad_s else None)
                  for i, g1 in enumerate(np.maximum(gamma1, floors))]
        capped = {i: joint.gamma1 for i, joint in enumerate(joints)
                  if i not in fixed and joint.gamma1 < 0.99 * max(gamma1[i], floors[i])}
        if capped:
            fixed.update(capped)
            continue
        low = {i: float(floors[i]) for i in range(n) if i not in fixed and gamma1[i] < floors[i]}
        if not low:
            break
        fixed.update(low)
    _check_room(gamma1, budget, limits, settings.torque_reserve, floors, names, s)
    for i in sorted(fixed):
        if joints[i].gamma1 <= floors[i] * 1.0001 and floors[i] > 0:
            notes.append(f"joint {names[i]!r}: gamma1 {joints[i].gamma1:.4g} rad/s^2, "
                         f"{DEMAND_FACTOR:g} times the {bounds.demand[i]:.4g} its trajectory "
                         "asks of the law (its damping, Coriolis terms and friction); the "
                         "other joints share what it leaves")
        else:
            notes.append(f"joint {names[i]!r}: gamma1 {joints[i].gamma1:.4g} rad/s^2, below "
                         f"the {budget_gamma1[i]:.4g} an even share of the torque budget "
                         f"gives, so that its loop, at most {settings.max_crossover_rad_s:g} "
                         "rad/s fast, meets (24); the other joints share what it leaves")
    for i, pole in enumerate(poles):
        if pole > 0.1 * joints[i].crossover_rad_s:
            notes.append(f"joint {names[i]!r}: its viscous terms (joint damping and friction) "
                         f"put a pole at {pole:.4g} 1/s in its loop, designed with it")
    gamma1 = np.array([j.gamma1 for j in joints])
    trial = SaturatedRiseGains(
        alpha1=[j.alpha1 for j in joints], alpha2=[j.alpha2 for j in joints],
        alpha3=[j.alpha3 for j in joints], gamma1=[j.gamma1 for j in joints],
        gamma2=[j.gamma2 for j in joints], beta=[1.0] * n)
    unmet = list(bounds.reasons)
    if np.all(np.isfinite(bounds.zeta_nd1)):
        need = bounds.zeta_nd1 + np.where(np.isfinite(bounds.zeta_nd2), bounds.zeta_nd2, 0.0) \
            / np.asarray(trial.alpha3)
        beta = BETA_FACTOR * need / gamma1
        if np.any(beta < BETA_MIN):
            notes.append(f"beta at least {BETA_MIN:g} on every joint: (24) asks less where N_d "
                         "is (nearly) zero along the trajectory (the arm held still, no "
                         "friction), and the gain must be positive")
            beta = np.maximum(beta, BETA_MIN)
    else:
        beta = np.full(n, 1.0)
        unmet.append("beta: no bound on N_d, so (24)'s condition on beta cannot be met; "
                     "beta = 1 is a guess")
    gains = _rounded(SaturatedRiseGains(
        alpha1=trial.alpha1, alpha2=trial.alpha2, alpha3=trial.alpha3, gamma1=trial.gamma1,
        gamma2=trial.gamma2, beta=[float(b) for b in beta]))
    proposed = copy.deepcopy(s)
    block = copy.deepcopy(proposed.controllers.get(DEFAULT_CONTROLLER)) \
        or controller_spec(DEFAULT_CONTROLLER).config_type()
    block.gains = gains
    proposed.controllers = {DEFAULT_CONTROLLER: block}
    proposed = validate_scenario(proposed)
    bound = budget.bound(gains.gamma1)
    for i, (b, limit) in enumerate(zip(bound, limits)):
        if b > limit:
            unmet.append(f"joint {names[i]!r}: the torque bound {b:.4g} N m exceeds the limit "
                         f"{limit:.4g} N m")
    if not s.gravity_feedforward and np.any(budget.gravity_acceleration_max > 0.01 * gamma1):
        worst = int(np.argmax(budget.gravity_acceleration_max / gamma1))
        unmet.append(f"without gravity feedforward the law itself must hold the arm: gravity "
                     f"asks up to {budget.gravity_acceleration_max[worst]:.3g} rad/s^2 of joint "
                     f"{names[worst]!r}'s gamma1 = {gamma1[worst]:.3g} (set gravity_feedforward)")
    if s.controller_inertia_scale != 1.0 or s.controller_model:
        unmet.append("the controller's model differs from the arm: (24) and the torque bound "
                     "are those of the controller's model")
    zetas = [j.zeta for j in joints]
    conditions = None
    if all(z is not None for z in zetas) and np.all(np.isfinite(bounds.zeta_nd1)):
        conditions = check_gain_conditions(
            gains, zeta=zetas, zeta_nd1=bounds.zeta_nd1,
            zeta_nd2=np.where(np.isfinite(bounds.zeta_nd2), bounds.zeta_nd2, 0.0))
        unmet += [f"(24) {name} fails" for name in conditions.failed()]
        if not np.all(np.isfinite(bounds.zeta_nd2)):
            unmet.append("(24) beta holds without the N_d' term (it has no bound)")
    else:
        missing = [names[i] for i, z in enumerate(zetas) if z is None]
        if missing:
            unmet.append(f"(24): no zeta meets the conditions on alpha3 and gamma2 of "
                         f"{', '.join(map(repr, missing))} at this bandwidth")
    unmet.append("(24)'s last condition, 4 lambda gamma_b > rho^2(||w(0)||), needs rho, which "
                 "is not known in closed form: the region of attraction is not claimed")
    for i, joint in enumerate(joints):
        if joint.phase_margin_deg <= 0:
            unmet.append(f"joint {names[i]!r}: no loop with gamma1 = {joint.gamma1:.4g} has a "
                         "positive phase margin (alpha1 >= 0.75 puts a zero too near its "
                         "crossover); the loop of the largest margin, "
                         f"{joint.phase_margin_deg:.3g} deg, is proposed")
        elif joint.phase_margin_deg < settings.phase_margin_deg - 0.5:
            unmet.append(f"joint {names[i]!r}: the linear loop's phase margin is "
                         f"{joint.phase_margin_deg:.3g} deg, below the "
                         f"{settings.phase_margin_deg:g} asked (with (24)'s conditions; without "
                         "them it reaches more)")
    diagram_pm = saturated = None
    if settings.margin_points:
        result = scenario_margins(proposed, DEFAULT_CONTROLLER, break_at="control",
                                  points=settings.margin_points, counterpart=False,
                                  progress=progress)
        diagram_pm = [row["phase_margin_deg"]["worst"] for row in result.summary()]
        saturated = [[result.times[k] for k in range(len(result.times)) if result.saturated[k][i]]
                     for i in range(n)]
        for i, pm in enumerate(diagram_pm):
            if saturated[i]:
                unmet.append(f"joint {names[i]!r} is at its bound gamma1 at t = "
                             f"{', '.join(f'{t:.3g}' for t in saturated[i])} s of the margins "
                             "run: its loop is open there (no margin), the joint behind its "
                             "trajectory")
            elif not math.isfinite(pm):
                unmet.append(f"joint {names[i]!r}: the diagram's loop never reaches gain 1 (no "
                             "crossover): no feedback at any frequency")
            elif pm < settings.phase_margin_deg - 2.0:
                unmet.append(f"joint {names[i]!r}: the diagram's worst phase margin is "
                             f"{pm:.3g} deg (the linear design's {joints[i].phase_margin_deg:.3g})")
    fair = {}
    for name in applicable_controllers(proposed)[0]:
        spec = controller_spec(name)
        if name != DEFAULT_CONTROLLER and spec.fair_config is not None:
            fair[name] = spec.fair_config(proposed)
    paper = _paper_rows(s, gains, budget) if _is_paper_arm(s) else None
    return GainDesign(scenario=proposed, settings=settings, gains=gains, joints=joints,
                      budget=budget, torque_limits_nm=limits, torque_bound_nm=bound, nd=bounds,
                      conditions=conditions, diagram_phase_margin_deg=diagram_pm, fair=fair,
                      unmet=unmet, paper=paper, notes=notes, joint_names=names,
                      saturated_at_s=saturated, budget_gamma1=budget_gamma1,
                      viscous_pole_per_s=[float(a) for a in poles])


def _design_joint(name: str, gamma1: float, settings: DesignSettings, delay: float,
                  pole: float, floor: float, bandwidth: float | None) -> JointDesign:
    """``design_joint`` for one joint; its refusal names the joint."""
    try:
        return design_joint(gamma1, phase_margin_deg=settings.phase_margin_deg,
                            bandwidth_rad_s=bandwidth, delay_s=delay,
                            conditions=settings.conditions,
                            max_crossover_rad_s=settings.max_crossover_rad_s,
                            damping_rad_s=pole, min_gamma1=floor)
    except ValueError as error:
        raise ValueError(f"joint {name!r}: {error}") from None


def _check_room(gamma1, budget: TorqueBudget, limits, reserve: float, floors,
                names: list[str], scenario: Scenario) -> None:
    """One line where the joints' least gamma1 (what their trajectory asks of the law)
    already takes more torque than a joint's limit gives."""
    usable = np.asarray(limits, dtype=float) * (1.0 - reserve)
    bound = budget.bound(gamma1)
    over = np.flatnonzero(bound > usable * (1 + 1e-9))
    if over.size and np.any(gamma1 <= floors * (1 + 1e-9)):
        i = int(over[np.argmax((bound / usable)[over])])
        damped = any(scenario.model_facts().damping)
        hint = ("set damping_feedforward: true (the law then need not push the desired motion "
                "through the joints' damping), or " if damped and not
                scenario.damping_feedforward else "")
        asking = [names[j] for j in range(len(names)) if gamma1[j] <= floors[j] * (1 + 1e-9)]
        raise ValueError(
            f"the trajectory asks more of the law than the torque limits give: with gamma1 "
            f"at {DEMAND_FACTOR:g} times what {', '.join(map(repr, asking))} need(s) to follow "
            f"it, the torque bound of joint {names[i]!r} is {bound[i]:.4g} N m, above its "
            f"{usable[i]:.4g} N m (its limit less the {100 * reserve:g} % reserve); "
            f"{hint}slow the trajectory (amplitude_deg, frequency_rad_s) or raise the limits")


def _rounded(gains: SaturatedRiseGains) -> SaturatedRiseGains:
    """Four significant digits (what a gains file shows is what runs); gamma1 rounded down,
    so the torque bound still holds."""
    def four(values, down=False):
        out = []
        for v in values:
            digits = 3 - math.floor(math.log10(abs(v))) if v else 0
            scale = 10.0 ** digits
            out.append(float((math.floor(v * scale) if down else round(v * scale)) / scale))
        return out
    return SaturatedRiseGains(alpha1=four(gains.alpha1), alpha2=four(gains.alpha2),
                              alpha3=four(gains.alpha3), gamma1=four(gains.gamma1, down=True),
                              gamma2=four(gains.gamma2), beta=four(gains.beta))


def _is_paper_arm(scenario: Scenario) -> bool:
    return os.path.basename(scenario.model) == PAPER_MODEL and scenario.num_joints == 2


def _paper_rows(scenario: Scenario, gains: SaturatedRiseGains, budget: TorqueBudget) -> list:
    """Per joint, the paper's gains and the proposal's, with the torque bound and the linear
    loop's crossover and phase margin of each."""
    paper = SaturatedRiseGains()
    rows = []
    for label, g in (("paper (section VI)", paper), ("proposed", gains)):
        bound = budget.bound(g.gamma1)
        for i in range(2):
            crossover, margin = _linear_margin(g, i)
            rows.append({"gains": label, "joint": i + 1, "alpha1": g.alpha1[i],
                         "alpha2": g.alpha2[i], "alpha3": g.alpha3[i], "gamma1": g.gamma1[i],
                         "gamma2": g.gamma2[i], "beta": g.beta[i],
                         "torque_bound_nm": float(bound[i]), "crossover_rad_s": crossover,
                         "phase_margin_deg": margin})
    return rows


def _linear_margin(gains: SaturatedRiseGains, i: int) -> tuple[float, float]:
    """Crossover and phase margin of joint ``i``'s ``return_ratio`` (python-control's
    ``stability_margins`` on its transfer function)."""
    control = require_control("design")
    a1, a2, a3, g1, g2 = (getattr(gains, name)[i] for name in ("alpha1", "alpha2", "alpha3",
                                                               "gamma1", "gamma2"))
    k = a2 + a3 + g2 - a1
    loop = control.tf(g1 * k * np.array([1.0, a1 + g2, a1 * g2 + 1.0]),
                      [1.0, g1 + g2, 0.0, 0.0, 0.0])
    _, margin, _, _, crossover, _ = control.stability_margins(loop)
    if not (math.isfinite(crossover) and crossover > 0):
        return math.nan, math.inf
    return float(crossover), float(margin)
