"""``satrise-drake margins``: loop margins of a scenario, linearised from its Drake diagram."""

from __future__ import annotations

from satrise_drake.assembly.loop import BREAK_POINTS
from satrise_drake.cli.common import (
    RunCounter,
    controller_option,
    info,
    max_duration,
    out_option,
    positive_int,
    quiet,
    scenario_changes,
    scenario_of,
    scenario_option,
)
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.margins import write_margins
from satrise_drake.runs.margins import scenario_margins


def add_parser(commands):
    command = commands.add_parser(
        "margins", help="loop margins of a scenario, linearised from its Drake diagram")
    scenario_option(command)
    controller_option(command)
    scenario_changes(command)
    command.add_argument("--break-at", choices=BREAK_POINTS, default="torque",
                         help="where the loop is broken: the plant's torque input (default), "
                              "the controller's output (before M_hat(q)) or the measured state")
    command.add_argument("--points", type=positive_int, default=12,
                         help="operating points over one period of the desired trajectory "
                              "(default 12)")
    command.add_argument("--without-friction", action="store_true",
                         help="linearise the arm without its friction (the paper's analysis)")
    out_option(command)
    max_duration(command)
    quiet(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    scenario = scenario_of(args)
    with output_lock(out):
        result = scenario_margins(scenario, args.controller, break_at=args.break_at,
                                  points=args.points, without_friction=args.without_friction,
                                  progress=None if args.quiet else RunCounter("operating points"))
        write_margins(result, out)
    for row in result.summary():
        pm, wc = row["phase_margin_deg"], row["crossover_rad_s"]
        line = (f"{row['channel']}: phase margin {pm['median']:.1f} deg (worst "
                f"{pm['worst']:.1f}) at {wc['median']:.1f} rad/s")
        if "delay_phase_deg" in row:
            line += (f"; continuous {row['continuous_phase_margin_deg']:.1f} deg at "
                     f"{row['continuous_crossover_rad_s']:.1f} rad/s: the sampled chain costs "
                     f"{row['delay_phase_deg']:.1f} deg there, a delay of "
                     f"{row['delay_ms']:.2f} ms")
        print(line)
    unstable = len(result.stable) - sum(result.stable)
    info(f"linearised at {len(result.times)} points ({unstable} unstable); wrote {out}")
    return 0
