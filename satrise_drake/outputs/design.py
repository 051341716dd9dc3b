"""Writing a gain design: ``gains.yaml`` (what ``simulate --gains`` takes), ``design.md``
and ``design.json``."""

from __future__ import annotations

import json
import math
from pathlib import Path

from satrise_drake.assembly.registry import DEFAULT_CONTROLLER
from satrise_drake.outputs.files import atomic_output_dir, plain_data
from satrise_drake.outputs.numbers import joint_labels


def gains_yaml(result) -> str:
    """The gains file's text: the saturated RISE gains and the baselines' fair blocks."""
    from pydrake.common.yaml import yaml_dump

    document = {DEFAULT_CONTROLLER: {"gains": plain_data(result.gains)}}
    document.update({name: plain_data(block) for name, block in result.fair.items()})
    header = (f"# satrise-drake design --scenario {result.scenario.name}: saturated RISE gains "
              f"for a phase margin of {result.settings.phase_margin_deg:g} deg within the "
              "torque limits,\n# the baselines' from their fair rules (see design.md).\n")
    return header + yaml_dump(document)


def design_document(result) -> dict:
    """``design.json``: everything ``design.md`` shows, as data."""
    return {
        "scenario": result.scenario.name,
        "settings": plain_data(result.settings),
        "gains": plain_data(result.gains),
        "joints": plain_data(result.joints),
        "torque_limits_nm": plain_data(result.torque_limits_nm),
        "torque_bound_nm": plain_data(result.torque_bound_nm),
        "mass_abs_max": plain_data(result.budget.mass_abs_max),
        "gravity_abs_max_nm": plain_data(result.budget.gravity_abs_max),
        "joint_names": list(result.joint_names),
        "viscous_pole_per_s": plain_data(result.viscous_pole_per_s),
        "demand_rad_s2": plain_data(result.nd.demand),
        "damping_feedforward_abs_max_nm": plain_data(result.budget.damping_abs_max),
        "saturated_at_s": plain_data(result.saturated_at_s),
        "zeta_nd1": plain_data(result.nd.zeta_nd1),
        "zeta_nd2": plain_data(result.nd.zeta_nd2),
        "conditions_hold": result.conditions.all_hold if result.conditions else None,
        "diagram_phase_margin_deg": plain_data(result.diagram_phase_margin_deg),
        "fair": plain_data(result.fair),
        "unmet": list(result.unmet),
        "notes": list(result.notes),
        "paper": plain_data(result.paper),
    }


def _cells(values, digits: str = ".4g") -> list[str]:
    return [("inf" if not math.isfinite(v) else format(v, digits)) for v in values]


def design_markdown(result) -> str:
    g, n = result.gains, len(result.joints)
    head = "| | " + " | ".join(joint_labels(result.joint_names, n)) + " |"
    rule = "|---|" + "---|" * n
    rows = [
        ("gamma1 [rad/s^2]", g.gamma1), ("alpha1", g.alpha1), ("alpha2", g.alpha2),
        ("alpha3", g.alpha3), ("gamma2", g.gamma2), ("beta", g.beta),
        ("crossover of the linear loop [rad/s]", [j.crossover_rad_s for j in result.joints]),
        ("its phase margin [deg]", [j.phase_margin_deg for j in result.joints]),
    ]
    if result.diagram_phase_margin_deg is not None:
        rows.append(("the diagram's worst phase margin [deg]", result.diagram_phase_margin_deg))
    rows += [
        ("the viscous pole of the joint's loop [1/s]", result.viscous_pole_per_s or [0.0] * n),
        ("max_t abs(q_d'' - h_d), what the trajectory asks of the law [rad/s^2]",
         result.nd.demand),
        ("torque bound sum_j max abs(M_hat_ij) gamma1_j + the feedforwards [N m]",
         result.torque_bound_nm),
        ("torque limit [N m]", result.torque_limits_nm),
        ("max abs(g_hat_i) over the range [N m]", result.budget.gravity_abs_max),
        ("zeta_Nd1, the bound (18) on N_d [rad/s^3]", result.nd.zeta_nd1),
        ("zeta_Nd2, the bound (18) on N_d' [rad/s^4]", result.nd.zeta_nd2),
    ]
    lines = [f"# Gains designed for `{result.scenario.name}`", "",
             (f"Phase margin asked: {result.settings.phase_margin_deg:g} deg per joint "
              f"({'with' if result.settings.conditions else 'without'} the conditions (24) on "
              f"alpha3 and gamma2); torque reserve {100 * result.settings.torque_reserve:g} %; "
              f"gravity feedforward {'on' if result.scenario.gravity_feedforward else 'off'}. "
              "`gains.yaml` holds the gains (`simulate --gains`, `compare --gains`)."), "",
             head, rule]
    lines += [f"| {label} | " + " | ".join(_cells(values)) + " |" for label, values in rows]
    lines.append("")
    if result.conditions is not None:
        lines += ["## The sufficient conditions (24)", "", "```",
                  result.conditions.to_text(), "```", ""]
    if result.notes:
        lines += ["## Choices", ""] + [f"- {line}" for line in result.notes] + [""]
    lines += ["## Not guaranteed", ""] + [f"- {line}" for line in result.unmet] + [""]
    if result.fair:
        lines += ["## The baselines' fair gains", "",
                  ", ".join(f"`{name}`" for name in result.fair)
                  + ": each spec's fair rule on the proposal (in `gains.yaml`).", ""]
    if result.paper:
        keys = ["alpha1", "alpha2", "alpha3", "gamma1", "gamma2", "beta", "torque_bound_nm",
                "crossover_rad_s", "phase_margin_deg"]
        lines += ["## Against the paper's gains", "",
                  ("The paper chose gamma1 = tau_max / max abs(M) (52 and 13 rad/s^2 under 60 "
                   "and 15 N m); the proposal spends each joint's own budget. The linear "
                   "loop's crossover and phase margin are those of the closed form "
                   "(`systems.gain_design.return_ratio`)."), "",
                  "| gains | joint | " + " | ".join(keys) + " |",
                  "|---|---|" + "---|" * len(keys)]
        for row in result.paper:
            lines.append(f"| {row['gains']} | {row['joint']} | "
                         + " | ".join(_cells([row[k] for k in keys])) + " |")
        lines.append("")
    return "\n".join(lines)


def write_design(result, out_dir: str) -> Path:
    """``gains.yaml``, ``design.json`` and ``design.md`` (last) as one folder; returns the
    path of ``gains.yaml``."""
    with atomic_output_dir(out_dir, final_file="design.md") as staging:
        folder = Path(staging)
        (folder / "gains.yaml").write_text(gains_yaml(result))
        (folder / "design.json").write_text(json.dumps(design_document(result), indent=2))
        (folder / "design.md").write_text(design_markdown(result))
    return Path(out_dir) / "gains.yaml"
