"""The robustness matrix as files: robustness.json and robustness.md."""

import os

import numpy as np

from satrise_drake.assembly.controllers import controller_label
from satrise_drake.outputs.files import atomic_output_dir, write_json
from satrise_drake.runs.robustness import CaseResult

ROBUSTNESS_FILES = ("robustness.json", "robustness.md")


def robustness_markdown(results: list[CaseResult]) -> str:
    lines = ["# Robustness matrix", "",
             ("Steady-state RMS error per joint [deg]; max |torque| over the run [N m] against "
              "what the actuators deliver."), "",
             ("| case | controller | error joint 1 | error joint 2 | max torque | actuator limits | "
              "all finite | within limits |"), "|---|---|---|---|---|---|---|---|"]
    for result in results:
        limits = ", ".join(f"{v:g}" for v in result.actuator_limits)
        for name, run in result.runs.items():
            s = run.summary
            errors = [("-" if e is None or not np.isfinite(e) else f"{e:.4f}") for e in s.rms_error_deg]
            lines.append(f"| {result.case.name} | {controller_label(name)} | {errors[0]} | "
                         f"{errors[1] if len(errors) > 1 else '-'} | "
                         f"{', '.join(f'{v:.1f}' for v in s.max_abs_torque_nm)} | {limits} | "
                         f"{s.all_finite} | {result.within_limits(name)} |")
        for name, reason in result.refused.items():
            lines.append(f"| {result.case.name} | {controller_label(name)} | refused: {reason} "
                         "| | | | | |")
    lines += ["", "## Best tracking per case", ""]
    for result in results:
        best = result.best()
        lines.append(f"- {result.case.name}: **{controller_label(best) if best else 'none'}**")
    return "\n".join(lines) + "\n"


def write_robustness(results: list[CaseResult], out_dir: str) -> dict[str, str]:
    with atomic_output_dir(out_dir, final_file="robustness.json") as staging:
        with open(os.path.join(staging, "robustness.md"), "w") as f:
            f.write(robustness_markdown(results))
        write_json(os.path.join(staging, "robustness.json"), {"cases": {
            result.case.name: {
                "scenario": result.case.scenario.name,
                "best": result.best(),
                "actuator_limits_nm": [float(v) for v in result.actuator_limits],
                "controllers": {name: {**run.summary.to_dict(),
                                       "within_limits": result.within_limits(name)}
                                for name, run in result.runs.items()},
                "refused": result.refused,
            } for result in results}})
    return {name: os.path.join(os.path.abspath(out_dir), name) for name in ROBUSTNESS_FILES}
