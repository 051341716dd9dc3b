"""Writing the zoo (``studies.zoo``): ``zoo.json`` (every figure) and ``zoo.md`` (the table
the docs show), as one folder."""

from __future__ import annotations

import json
import math
from pathlib import Path

from satrise_drake.outputs.files import atomic_output_dir, plain_data
from satrise_drake.outputs.numbers import none_or, significant

ZOO_FILES = ("zoo.json", "zoo.md")


def zoo_document(rows, *, targets: dict, machine: str = "") -> dict:
    """``zoo.json``: the figures of every row, and what they were held to."""
    return {"targets": targets, "machine": machine, "rows": [plain_data(row) for row in rows]}


def _worst(figures) -> str:
    return significant(max(figures.rms_error_deg)) if figures else "-"


def zoo_markdown(rows, *, targets: dict) -> str:
    head = ("| arm | joints | damping [N m s/rad] | fastest viscous mode [s] | design [s] | "
            "worst RMS, continuous [deg] | worst RMS, 1 kHz [deg] | worst torque / limit | "
            "worst phase margin [deg] | real time, continuous / 1 kHz | result |")
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        damping = ([d for d in row.damping if d] or [0.0])
        spread = (significant(min(damping)) if min(damping) == max(damping)
                  else f"{significant(min(damping))} to {significant(max(damping))}")
        torque = max((f.torque_over_limit for f in (row.continuous, row.sampled) if f),
                     default=math.nan)
        speed = " / ".join(significant(f.real_time_factor, 2) + "x" if f else "-"
                           for f in (row.continuous, row.sampled))
        result = "meets" if row.meets else "; ".join(row.status)
        lines.append(
            f"| {row.arm} | {row.joints} | {spread} | {none_or(row.viscous_time_constant_s)} | "
            f"{none_or(row.design_time_s, '-')} | {_worst(row.continuous)} | "
            f"{_worst(row.sampled)} | {significant(torque)} | "
            f"{none_or(row.worst_phase_margin_deg, '-')} | {speed} | {result} |")
    lines += ["", (f"Figures met: every joint's steady-state RMS error below "
                   f"{targets['continuous_rms_deg']:g} deg continuous and "
                   f"{targets['sampled_rms_deg']:g} deg at 1 kHz, finite, inside the effort, "
                   "position and speed limits."), ""]
    return "\n".join(lines)


def write_zoo(rows, out_dir: str, *, targets: dict, machine: str = "") -> Path:
    """``ZOO_FILES`` into ``out_dir`` (replaced whole); returns the path of ``zoo.md``."""
    with atomic_output_dir(out_dir, final_file="zoo.md") as staging:
        folder = Path(staging)
        (folder / "zoo.json").write_text(json.dumps(
            zoo_document(rows, targets=targets, machine=machine), indent=2))
        (folder / "zoo.md").write_text(zoo_markdown(rows, targets=targets))
    return Path(out_dir) / "zoo.md"
