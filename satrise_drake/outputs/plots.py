"""Matplotlib figures of a run: tracking errors and torques, in degrees and N m."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # Files only; never opens a window.
# The Agg backend's extension module, loaded with the package rather than at the first
# figure: an interrupt inside an extension module's first import becomes an ImportError, so
# the command line loads the extensions it needs while it holds its signals back.
import matplotlib.backends.backend_agg
import matplotlib.pyplot as plt
import numpy as np

from satrise_drake.outputs.numbers import joint_labels, significant, tick_formatter
from satrise_drake.runs.run import Run


def plot_tracking_error(run: Run, path: str, *, zoom_deg: float | None = None) -> None:
    """Tracking error ``e1 = q_d - q`` per joint [deg], full run and steady state.

    The left column shows the whole run (the arm starts a full turn away); the right
    column zooms onto the steady state (t >= steady_state_from_s).
    """
    e1 = np.degrees(run["e1"])
    t = run.t
    n = e1.shape[1]
    t_ss = run.summary.steady_state_from_s
    fig, axes = plt.subplots(n, 2, figsize=(11, 2.6 * n + 0.6), squeeze=False,
                             sharex="col", gridspec_kw={"width_ratios": [1, 1.4]})
    steady = t >= t_ss
    names = joint_labels(run.summary.joint_names, n)
    for i in range(n):
        ax_full, ax_ss = axes[i]
        ax_full.plot(t, e1[:, i], color=f"C{i}", lw=1.0)
        ax_full.set_ylabel(f"$e_{{1,{i + 1}}}$ [deg]")
        ax_full.axhline(0, color="0.6", lw=0.6)
        ax_full.grid(alpha=0.3)
        if np.any(steady):
            ax_ss.plot(t[steady], e1[steady, i], color=f"C{i}", lw=0.8)
            limit = zoom_deg or max(1e-3, 1.2 * float(np.max(np.abs(e1[steady, i]))))
            ax_ss.set_ylim(-limit, limit)
        ax_ss.axhline(0, color="0.6", lw=0.6)
        ax_ss.grid(alpha=0.3)
        ax_ss.yaxis.set_major_formatter(tick_formatter())
        ax_ss.set_title(f"{names[i]}, steady state: RMS "
                        f"{significant(run.summary.rms_error_deg[i])} deg", fontsize=9)
    axes[0, 0].set_title(f"{run.summary.controller}: tracking error", fontsize=9)
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_torque(run: Run, path: str, torque_limits_nm) -> None:
    """Applied torque per joint [N m] with the saturation limits drawn."""
    tau = run["tau"]
    t = run.t
    n = tau.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.3 * n + 0.6), squeeze=False, sharex=True)
    names = joint_labels(run.summary.joint_names, n)
    for i in range(n):
        ax = axes[i, 0]
        ax.plot(t, tau[:, i], color=f"C{i}", lw=0.8)
        limit = float(torque_limits_nm[i])
        for sign in (-1, 1):
            ax.axhline(sign * limit, color="k", ls="--", lw=0.8)
        ax.set_ylim(-1.15 * limit, 1.15 * limit)
        ax.set_ylabel(f"$\\tau_{i + 1}$ [N m]")
        ax.grid(alpha=0.3)
        ax.set_title(f"{names[i]}: limit +-{limit:g} N m, steady-state RMS "
                     f"{significant(run.summary.rms_torque_nm[i])} N m", fontsize=9)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
