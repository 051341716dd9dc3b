"""The section VI comparison as files: comparison.json, comparison.md and Figures 1 and 2."""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from satrise_drake.assembly.controllers import controller_label, controller_spec
from satrise_drake.outputs.files import atomic_output_dir, write_json
from satrise_drake.runs.run import Run

COMPARISON_FILES = ("comparison.json", "comparison.md", "fig1_tracking_errors.png",
                    "fig2_torques.png")



def _paper_hardware(name: str) -> dict | None:
    """Section VI's hardware figures of a registered controller, if the paper has them."""
    try:
        return controller_spec(name).paper_hardware
    except ValueError:
        return None


def comparison_markdown(runs: dict[str, Run], scenario_name: str,
                        reference: dict[str, Run] | None = None, reference_name: str = "") -> str:
    """The section VI table, this project's figures beside the paper's, and the rankings;
    with ``reference`` (runs of another scenario) also a table setting the two side by side."""
    lines = [f"# Section VI comparison: scenario `{scenario_name}`", ""]
    first = next(iter(runs.values())).summary
    lines.append(f"Steady state: t >= {first.steady_state_from_s:g} s of {first.duration_s:g} s. "
                 "Simulation figures first, the paper's hardware figures in brackets.")
    lines += ["", ("| controller | RMS error joint 1 [deg] | RMS error joint 2 [deg] | "
                   "RMS torque joint 1 [N m] | RMS torque joint 2 [N m] | max torque [N m] | "
                   "all finite |"), "|---|---|---|---|---|---|---|"]
    for name, run in runs.items():
        s = run.summary
        paper = _paper_hardware(name)

        def cell(values, key, i, fmt, paper=paper):
            text = format(values[i], fmt)
            return f"{text} ({format(paper[key][i], fmt)})" if paper else text

        lines.append(
            f"| {controller_label(name)} | {cell(s.rms_error_deg, 'rms_error_deg', 0, '.4f')} | "
            f"{cell(s.rms_error_deg, 'rms_error_deg', 1, '.4f')} | "
            f"{cell(s.rms_torque_nm, 'rms_torque_nm', 0, '.3f')} | "
            f"{cell(s.rms_torque_nm, 'rms_torque_nm', 1, '.3f')} | "
            f"{', '.join(f'{v:.1f}' for v in s.max_abs_torque_nm)} | {s.all_finite} |")
    if reference:
        lines += _beside(runs, scenario_name, reference, reference_name)
    lines += ["", "## Rankings", ""]
    names = list(runs)
    errors = np.array([runs[name].summary.rms_error_deg for name in names], dtype=float)
    if not np.all(np.isfinite(errors)):
        lines.append("- No ranking: some run has no steady state (it ended before "
                     f"t = {first.steady_state_from_s:g} s or went non-finite).")
        return "\n".join(lines) + "\n"
    for joint in range(errors.shape[1]):
        best = names[int(np.argmin(errors[:, joint]))]
        order = " < ".join(controller_label(names[i]) for i in np.argsort(errors[:, joint]))
        lines.append(f"- Joint {joint + 1}: lowest steady-state RMS error: "
                     f"**{controller_label(best)}** ({order}).")
    if "saturated-rise" in runs:
        rise_best = all(names[int(np.argmin(errors[:, j]))] == "saturated-rise"
                        for j in range(errors.shape[1]))
        lines.append(f"- The saturated RISE controller has the lowest error on every joint, as "
                     f"on the paper's hardware: **{'yes' if rise_best else 'no'}**.")
    if {"pid-antiwindup", "adaptive-bounded"} <= set(runs):
        pid = np.array(runs["pid-antiwindup"].summary.rms_error_deg)
        ada = np.array(runs["adaptive-bounded"].summary.rms_error_deg)
        holds = ada[0] < pid[0] and ada[1] > pid[1]
        lines.append(
            "- The paper's order between the baselines (adaptive better than PID on joint 1, "
            f"worse on joint 2): **{'holds' if holds else 'does not hold'}** here "
            f"(joint 1: adaptive {ada[0]:.4f} vs PID {pid[0]:.4f} deg; joint 2: adaptive "
            f"{ada[1]:.4f} vs PID {pid[1]:.4f} deg).")
    return "\n".join(lines) + "\n"


def _beside(runs, name, reference, reference_name) -> list[str]:
    lines = ["", f"## Beside `{reference_name}`", "",
             f"Steady-state RMS error [deg]: `{name}` / `{reference_name}` / paper hardware.", "",
             "| controller | joint 1 | joint 2 |", "|---|---|---|"]
    for controller, run in runs.items():
        ref = reference.get(controller)
        paper = (_paper_hardware(controller) or {}).get("rms_error_deg")
        cells = []
        for i in range(len(run.summary.rms_error_deg)):
            parts = [f"{run.summary.rms_error_deg[i]:.4f}",
                     f"{ref.summary.rms_error_deg[i]:.4f}" if ref else "-",
                     f"{paper[i]:.4f}" if paper else "-"]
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


def plot_tracking_errors(runs: dict[str, Run], path: str) -> None:
    """Figure 1: e1 [deg] of both joints per controller; symlog so turns and hundredths show."""
    fig, axes = _panels(runs, "Tracking errors (symmetric log scale, linear within +-0.1 deg)")
    for ax, run in zip(axes, runs.values()):
        e1 = np.degrees(run["e1"])
        for i in range(e1.shape[1]):
            ax.plot(run.t, e1[:, i], lw=0.8, label=f"joint {i + 1}")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_ylabel("$e_1$ [deg]")
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_torques(runs: dict[str, Run], path: str, torque_limits_nm) -> None:
    """Figure 2: applied torques [N m] per controller, with the limits drawn."""
    fig, axes = _panels(runs, "Control torques; dashed: the torque limits")
    for ax, run in zip(axes, runs.values()):
        tau = run["tau"]
        for i in range(tau.shape[1]):
            line, = ax.plot(run.t, tau[:, i], lw=0.7, label=f"joint {i + 1}")
            for sign in (-1, 1):
                ax.axhline(sign * torque_limits_nm[i], color=line.get_color(), ls="--", lw=0.8)
        ax.set_ylabel(r"$\tau$ [N m]")
        ax.set_ylim(-1.1 * max(torque_limits_nm), 1.1 * max(torque_limits_nm))
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_comparison(runs: dict[str, Run], out_dir: str, scenario_name: str,
                     torque_limits_nm, reference: dict[str, Run] | None = None,
                     reference_name: str = "") -> dict[str, str]:
    """Writes ``COMPARISON_FILES`` atomically (``comparison.json`` last); with
    ``reference``, ``comparison.json`` also holds its summaries under ``"reference"``."""
    with atomic_output_dir(out_dir, final_file="comparison.json") as staging:
        plot_tracking_errors(runs, os.path.join(staging, "fig1_tracking_errors.png"))
        plot_torques(runs, os.path.join(staging, "fig2_torques.png"), torque_limits_nm)
        with open(os.path.join(staging, "comparison.md"), "w") as f:
            f.write(comparison_markdown(runs, scenario_name, reference, reference_name))
        data = {"controllers": {name: run.summary.to_dict() for name, run in runs.items()}}
        if reference:
            data["reference"] = {"scenario": reference_name, "controllers": {
                name: run.summary.to_dict() for name, run in reference.items()}}
        write_json(os.path.join(staging, "comparison.json"), data)
    return {name: os.path.join(os.path.abspath(out_dir), name) for name in COMPARISON_FILES}
