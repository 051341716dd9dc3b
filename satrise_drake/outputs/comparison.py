"""The section VI comparison as files: comparison.json, comparison.md and Figures 1 and 2,
for an arm of any number of joints."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from satrise_drake.assembly.registry import controller_label, controller_spec
from satrise_drake.outputs.files import atomic_output_dir, write_json
from satrise_drake.outputs.numbers import joint_labels, significant
from satrise_drake.runs.compare import Comparison
from satrise_drake.runs.run import Run

# Significant figures of the comparison's tables: the rankings below them rest on no digit
# that is not shown (a tie at these digits is a tie to the reader).
TABLE_DIGITS = 4

COMPARISON_FILES = ("comparison.json", "comparison.md", "fig1_tracking_errors.png",
                    "fig2_torques.png")
# The joints of the paper's arm, whose hardware figures section VI gives.
PAPER_JOINTS = 2


def _paper_hardware(name: str, joints: int) -> dict | None:
    """Section VI's hardware figures of a registered controller, if the paper has them and
    the arm has the paper's joints."""
    if joints != PAPER_JOINTS:
        return None
    try:
        return controller_spec(name).paper_hardware
    except ValueError:
        return None


def _joints(runs: dict[str, Run]) -> int:
    return len(next(iter(runs.values())).summary.rms_error_deg)


def comparison_markdown(comparison: Comparison,
                        reference: Comparison | None = None) -> str:
    """The section VI table (one column per joint; the paper's hardware figures beside this
    project's where the arm has the paper's two joints), what was left out and why, and the
    rankings; with ``reference`` (a comparison on another scenario) also a table setting the
    two side by side."""
    runs, scenario_name = comparison.runs, comparison.scenario.name
    n = _joints(runs)
    lines = [f"# Section VI comparison: scenario `{scenario_name}`", ""]
    first = next(iter(runs.values())).summary
    paper = n == PAPER_JOINTS and any(_paper_hardware(name, n) for name in runs)
    lines.append(f"Steady state: t >= {first.steady_state_from_s:g} s of {first.duration_s:g} s. "
                 + ("Simulation figures first, the paper's hardware figures in brackets."
                    if paper else f"The arm has {n} joints; the paper's hardware figures are "
                    f"for its {PAPER_JOINTS}-joint arm and are not shown."))
    joints = joint_labels(first.joint_names, n)
    header = (["controller"] + [f"RMS error {joints[i]} [deg]" for i in range(n)]
              + [f"RMS torque {joints[i]} [N m]" for i in range(n)]
              + ["max torque [N m]", "gains", "all finite"])
    lines += ["", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name, run in runs.items():
        s = run.summary
        figures = _paper_hardware(name, n)

        def cell(values, key, i, figures=figures):
            # The paper's figures as it prints them (errors to 4 decimals, torques to 3).
            text = significant(values[i], TABLE_DIGITS)
            published = ".4f" if key == "rms_error_deg" else ".3f"
            return f"{text} ({format(figures[key][i], published)})" if figures else text

        cells = ([controller_label(name)]
                 + [cell(s.rms_error_deg, "rms_error_deg", i) for i in range(n)]
                 + [cell(s.rms_torque_nm, "rms_torque_nm", i) for i in range(n)]
                 + [", ".join(significant(v) for v in s.max_abs_torque_nm),
                    comparison.gains_from.get(name, "scenario"), str(s.all_finite)])
        lines.append("| " + " | ".join(cells) + " |")
    if comparison.left_out:
        lines += ["", "Left out:", ""]
        lines += [f"- {controller_label(name)}: {why}" for name, why in comparison.left_out.items()]
    if reference:
        lines += _beside(comparison, reference)
    lines += ["", "## Rankings", ""]
    names = list(runs)
    errors = np.array([runs[name].summary.rms_error_deg for name in names], dtype=float)
    if not np.all(np.isfinite(errors)):
        lines.append("- No ranking: some run has no steady state (it ended before "
                     f"t = {first.steady_state_from_s:g} s or went non-finite).")
        return "\n".join(lines) + "\n"
    for joint in range(n):
        best = names[int(np.argmin(errors[:, joint]))]
        order = " < ".join(controller_label(names[i]) for i in np.argsort(errors[:, joint]))
        lines.append(f"- {joints[joint]}: lowest steady-state RMS error: "
                     f"**{controller_label(best)}** ({order}).")
    lines += _paper_rankings(runs, n)
    return "\n".join(lines) + "\n"


def _paper_rankings(runs: dict[str, Run], n: int) -> list[str]:
    """Per joint, whether this comparison orders the controllers the paper has figures for
    as the paper's hardware did."""
    known = [name for name in runs if _paper_hardware(name, n)]
    if len(known) < 2:
        return []
    lines = []
    joints = joint_labels(next(iter(runs.values())).summary.joint_names, n)
    for joint in range(n):
        paper = sorted(known, key=lambda c: _paper_hardware(c, n)["rms_error_deg"][joint])
        here = sorted(known, key=lambda c: runs[c].summary.rms_error_deg[joint])
        holds = paper == here
        lines.append(
            f"- {joints[joint]}, the paper's hardware order "
            f"({' < '.join(controller_label(c) for c in paper)}): "
            f"**{'holds' if holds else 'does not hold'}** here"
            + ("." if holds else f" ({' < '.join(controller_label(c) for c in here)})."))
    return lines


def _beside(comparison: Comparison, reference: Comparison) -> list[str]:
    runs, n = comparison.runs, _joints(comparison.runs)
    name, reference_name = comparison.scenario.name, reference.scenario.name
    paper_shown = n == PAPER_JOINTS
    joints = joint_labels(next(iter(runs.values())).summary.joint_names, n)
    lines = ["", f"## Beside `{reference_name}`", "",
             f"Steady-state RMS error [deg]: `{name}` / `{reference_name}`"
             + (" / paper hardware." if paper_shown else "."), "",
             "| controller | " + " | ".join(joints) + " |",
             "|---|" + "---|" * n]
    for controller, run in runs.items():
        ref = reference.runs.get(controller)
        figures = (_paper_hardware(controller, n) or {}).get("rms_error_deg")
        cells = []
        for i in range(n):
            parts = [significant(run.summary.rms_error_deg[i], TABLE_DIGITS),
                     significant(ref.summary.rms_error_deg[i], TABLE_DIGITS) if ref else "-"]
            if paper_shown:
                parts.append(f"{figures[i]:.4f}" if figures else "-")
            cells.append(" / ".join(parts))
        lines.append(f"| {controller_label(controller)} | {' | '.join(cells)} |")
    return lines


def _panels(runs, title):
    fig, axes = plt.subplots(len(runs), 1, figsize=(9, 2.6 * len(runs) + 0.4), sharex=True,
                             squeeze=False)
    for k, (ax, name) in enumerate(zip(axes[:, 0], runs)):
        ax.set_title(f"{chr(ord('a') + k)}) {controller_label(name)}", loc="left", fontsize=10)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    return fig, axes[:, 0]


def _legend(ax, joints: int) -> None:
    ax.legend(loc="upper right", fontsize=8, ncol=max(1, (joints + 3) // 4))


def plot_tracking_errors(runs: dict[str, Run], path: str) -> None:
    """Figure 1: e1 [deg] of every joint per controller; symlog so turns and hundredths show."""
    fig, axes = _panels(runs, "Tracking errors (symmetric log scale, linear within +-0.1 deg)")
    for ax, run in zip(axes, runs.values()):
        e1 = np.degrees(run["e1"])
        for i in range(e1.shape[1]):
            ax.plot(run.t, e1[:, i], lw=0.8,
                    label=joint_labels(run.summary.joint_names, e1.shape[1])[i])
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_ylabel("$e_1$ [deg]")
        _legend(ax, e1.shape[1])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_torques(runs: dict[str, Run], path: str, torque_limits_nm) -> None:
    """Figure 2: applied torques [N m] per controller, with the limits drawn."""
    fig, axes = _panels(runs, "Control torques; dashed: the torque limits")
    for ax, run in zip(axes, runs.values()):
        tau = run["tau"]
        for i in range(tau.shape[1]):
            line, = ax.plot(run.t, tau[:, i], lw=0.7,
                            label=joint_labels(run.summary.joint_names, tau.shape[1])[i])
            for sign in (-1, 1):
                ax.axhline(sign * torque_limits_nm[i], color=line.get_color(), ls="--", lw=0.8)
        ax.set_ylabel(r"$\tau$ [N m]")
        ax.set_ylim(-1.1 * max(torque_limits_nm), 1.1 * max(torque_limits_nm))
        _legend(ax, tau.shape[1])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def comparison_document(comparison: Comparison, reference: Comparison | None = None) -> dict:
    """comparison.json: every run's summary, what was left out, and the reference's."""
    data = {"scenario": comparison.scenario.name,
            "controllers": {name: run.summary.to_dict() for name, run in comparison.runs.items()},
            "gains_from": dict(comparison.gains_from), "left_out": dict(comparison.left_out)}
    if reference:
        data["reference"] = {"scenario": reference.scenario.name, "controllers": {
            name: run.summary.to_dict() for name, run in reference.runs.items()}}
    return data


def write_comparison(comparison: Comparison, out_dir: str,
                     reference: Comparison | None = None) -> dict[str, str]:
    """Writes ``COMPARISON_FILES`` atomically (``comparison.json`` last)."""
    limits = comparison.scenario.torque_limits_nm
    with atomic_output_dir(out_dir, final_file="comparison.json") as staging:
        plot_tracking_errors(comparison.runs, os.path.join(staging, "fig1_tracking_errors.png"))
        plot_torques(comparison.runs, os.path.join(staging, "fig2_torques.png"), limits)
        with open(os.path.join(staging, "comparison.md"), "w") as f:
            f.write(comparison_markdown(comparison, reference))
        write_json(os.path.join(staging, "comparison.json"),
                   comparison_document(comparison, reference))
    return {name: os.path.join(os.path.abspath(out_dir), name) for name in COMPARISON_FILES}
