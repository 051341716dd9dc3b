"""The robustness matrix as files: robustness.json and robustness.md."""

import os

from satrise_drake.assembly.registry import controller_label
from satrise_drake.outputs.files import atomic_output_dir, write_json
from satrise_drake.outputs.numbers import joint_labels, significant
from satrise_drake.runs.robustness import CaseResult

ROBUSTNESS_FILES = ("robustness.json", "robustness.md")


def robustness_markdown(results: list[CaseResult]) -> str:
    n = max((len(run.summary.rms_error_deg) for r in results for run in r.runs.values()),
            default=len(results[0].actuator_limits) if results else 0)
    names = next((run.summary.joint_names for r in results for run in r.runs.values()), [])
    header = (["case", "controller"] + [f"error {label}" for label in joint_labels(names, n)]
              + ["max torque", "actuator limits", "all finite", "within limits"])
    lines = ["# Robustness matrix", "",
             ("Steady-state RMS error per joint [deg]; max |torque| over the run [N m] against "
              "what the actuators deliver."), "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for result in results:
        limits = ", ".join(f"{v:g}" for v in result.actuator_limits)
        for name, run in result.runs.items():
            s = run.summary
            errors = [significant(e, 4) for e in s.rms_error_deg]
            cells = ([result.case.name, controller_label(name)] + errors
                     + [", ".join(significant(v) for v in s.max_abs_torque_nm), limits,
                        str(s.all_finite), str(result.within_limits(name))])
            lines.append("| " + " | ".join(cells) + " |")
        for name, reason in result.refused.items():
            cells = [result.case.name, controller_label(name), f"refused: {reason}"]
            lines.append("| " + " | ".join(cells + [""] * (len(header) - len(cells))) + " |")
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
