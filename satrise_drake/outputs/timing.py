"""A driven run's timing: ``timing.json`` and ``timing.png`` (histograms of the status period
and of the status-to-command time)."""

from __future__ import annotations

import json
import os

import numpy as np


def timing_document(timing, robot: dict | None = None, settings: dict | None = None,
                    stop: dict | None = None) -> dict:
    """The figures of ``timing.json``: the controller side's (``lab.sampler.Timing.summary``,
    times in seconds), why the run stopped (``lab.drive.Stop``), the robot's report if there
    is one (its fresh and stale commands, its hold-offs), and how the run was connected."""
    document = {"controller": timing.summary()}
    if stop is not None:
        document["stop"] = stop
    if robot is not None:
        document["robot"] = robot
        samples = robot.get("fresh", 0) + robot.get("stale", 0) + robot.get("held_off", 0)
        document["robot"]["stale_share"] = robot.get("stale", 0) / samples if samples else None
    if settings is not None:
        document["connection"] = settings
    return document


def plot_timing(timing, path: str) -> None:
    """Histograms [ms] of the status period and the status-to-command time, the period
    marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, values, title in ((axes[0], timing.status_period_s, "period between statuses"),
                              (axes[1], timing.status_to_command_s,
                               "status received to command sent")):
        ms = 1e3 * values[np.isfinite(values)]
        if ms.size:
            ax.hist(ms, bins=80, color="tab:blue", alpha=0.8)
            ax.set_yscale("log")
        ax.axvline(1e3 * timing.period_s, color="tab:red", lw=1, label="control period")
        ax.set_xlabel(f"{title} [ms]")
        ax.set_ylabel("samples")
        ax.legend()
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_timing(folder: str, timing, robot: dict | None = None,
                 settings: dict | None = None, stop: dict | None = None) -> None:
    """``timing.json`` and ``timing.png`` into ``folder`` (a run's staging folder)."""
    with open(os.path.join(folder, "timing.json"), "w") as f:
        json.dump(timing_document(timing, robot, settings, stop), f, indent=2)
        f.write("\n")
    plot_timing(timing, os.path.join(folder, "timing.png"))
