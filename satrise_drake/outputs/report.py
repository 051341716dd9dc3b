"""Writing one run to a folder: summary.json, log.npz and the two figures."""

from __future__ import annotations

import os

from satrise_drake.outputs.files import atomic_output_dir, write_json, write_npz
from satrise_drake.outputs.plots import plot_torque, plot_tracking_error
from satrise_drake.runs.run import Run

RUN_FILES = ("summary.json", "log.npz", "tracking_error.png", "torque.png")


def write_run(run: Run, out_dir: str, torque_limits_nm, extra=None) -> dict[str, str]:
    """Writes ``RUN_FILES`` of ``run`` into ``out_dir`` atomically; returns their paths.
    ``extra(folder)``, if given, writes more files into the same folder first (a driven
    run's timing)."""
    with atomic_output_dir(out_dir) as staging:
        if extra is not None:
            extra(staging)
        write_npz(os.path.join(staging, "log.npz"), run.to_npz_dict())
        plot_tracking_error(run, os.path.join(staging, "tracking_error.png"))
        plot_torque(run, os.path.join(staging, "torque.png"), torque_limits_nm)
        write_json(os.path.join(staging, "summary.json"), run.summary.to_dict())
    return {name: os.path.join(os.path.abspath(out_dir), name) for name in RUN_FILES}
