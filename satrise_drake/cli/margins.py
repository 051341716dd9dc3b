"""``satrise-drake margins``: loop margins of a scenario, linearised from its Drake diagram."""

from __future__ import annotations

import math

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
from satrise_drake.outputs.numbers import none_or, significant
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
        if not math.isfinite(wc["median"]):
            line = f"{row['channel']}: no gain crossover (phase margin none)"
        else:
            line = (f"{row['channel']}: phase margin {none_or(pm['median'])} deg (worst "
                    f"{none_or(pm['worst'])}) at {none_or(wc['median'])} rad/s")
        if "delay_phase_deg" in row:
            line += (f"; continuous {none_or(row['continuous_phase_margin_deg'])} deg at "
                     f"{none_or(row['continuous_crossover_rad_s'])} rad/s: the sampled chain "
                     f"costs {none_or(row['delay_phase_deg'])} deg there, a delay of "
                     f"{none_or(row['delay_ms'])} ms")
        print(line)
    for k, channels in enumerate(result.saturated):
        at_bound = [result.channels[i] for i, flag in enumerate(channels) if flag]
        if at_bound:
            print(f"at t = {significant(result.times[k])} s: {', '.join(at_bound)} at the "
                  "controller's bound (the loop open there: no margin)")
    unstable = result.unstable()
    for t, channels in unstable.items():
        print(f"at t = {significant(t)} s the linear loop is unstable"
              + (f": {', '.join(channels)} with a negative phase margin" if channels else ""))
    info(f"linearised at {len(result.times)} points ({len(unstable)} unstable); wrote {out}")
    return 0
