"""Accuracy against cost of the continuous witness form's integration settings.

For each (integrator, accuracy, switch resolution) of the grid, runs the paper scenario
(saturated RISE, witness form) and measures its wall time, steps and the largest deviation of
e1 from the stored continuous reference of the benchmark (``reference-continuous.npz``;
computed and stored first, as the benchmark does, if missing or made for other settings).
Writes ``settings.md`` to ``--out`` (default ``out/bench``; the documentation's, with
``--out docs/results/bench``, beside the benchmark's
results).
The scenario's defaults (``simulation:`` in ``models/paper-experiment.yaml``) were chosen
from this table (documentation, "Performance").

    python -m satrise_drake.bench.settings [--out DIR]
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

from satrise_drake.assembly import load_scenario
from satrise_drake.bench.variants import max_deviation_deg, reference_e1
from satrise_drake.runs import simulate

# (integrator, accuracy, switch resolution [s]).
GRID = [
    ("runge_kutta3", 1e-3, 1e-3),
    ("runge_kutta3", 1e-3, 1e-4),
    ("runge_kutta3", 1e-4, 1e-3),
    ("runge_kutta3", 1e-4, 1e-4),
    ("runge_kutta3", 1e-5, 1e-4),
    ("runge_kutta3", 1e-4, 3e-5),
    ("runge_kutta5", 1e-4, 1e-4),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/bench"))
    args = parser.parse_args()
    scenario = load_scenario()
    reference = reference_e1(scenario, "continuous", args.out)
    rows = []
    for integrator, accuracy, resolution in GRID:
        s = copy.deepcopy(scenario)
        s.simulation.simulator.integration_scheme = integrator
        s.simulation.simulator.accuracy = accuracy
        s.simulation.switch_resolution_s = resolution
        run = simulate(s)
        deviation = max_deviation_deg(run["e1"], reference) if run.summary.all_finite else float("nan")
        rows.append((integrator, accuracy, resolution, run.summary.wall_time_s,
                     run.stats["integrator_steps"], run.stats["derivative_evaluations"],
                     run.summary.sign_switch_events, deviation, run.summary.rms_error_deg))
        print(rows[-1], flush=True)
    default = scenario.simulation
    lines = [
        "# Integration settings of the witness form: accuracy against cost",
        "",
        (f"Paper scenario, {scenario.duration_s:g} s, saturated RISE; deviation = max |e1 - e1_ref| "
         "on the 1 ms grid against the benchmark's continuous reference. Default: "
         f"{default.simulator.integration_scheme}, accuracy {default.simulator.accuracy:g}, switch resolution "
         f"{default.switch_resolution_s:g} s. Wall times are of one shared machine: compare "
         "them within this table only."),
        "",
        ("| integrator | accuracy | switch resolution [s] | wall [s] | steps | derivative "
         "evaluations | switch events | max e1 deviation [deg] | RMS error [deg] |"),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for integrator, accuracy, resolution, wall, steps, evaluations, switches, dev, err in rows:
        lines.append(f"| {integrator} | {accuracy:g} | {resolution:g} | {wall:.1f} | {steps:,} | "
                     f"{evaluations:,} | {switches[0]:,} / {switches[1]:,} | {dev:.2e} | "
                     f"{err[0]:.4f} / {err[1]:.4f} |")
    (args.out / "settings.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
