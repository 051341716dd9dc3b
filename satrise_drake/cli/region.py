"""``satrise-drake region``: the empirical region of attraction."""

from __future__ import annotations

from satrise_drake.cli.common import (
    RunCounter,
    cluster_options,
    controller_option,
    info,
    out_option,
    positive_float,
    positive_int,
    run_window,
    scenario_of,
    scenario_option,
)
from satrise_drake.cli.studies_exit import study_exit
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.study import write_region
from satrise_drake.studies.cluster import StudyInterrupted, dask_client
from satrise_drake.studies.region import initial_offset_deg, offsets_grid, region


def add_parser(commands):
    command = commands.add_parser("region", help="the empirical region of attraction")
    controller_option(command, required=True)
    scenario_option(command)
    out_option(command)
    command.add_argument("--points", type=positive_int, default=9,
                         help="grid points per joint (default 9)")
    command.add_argument("--span-turns", type=positive_float, default=2.0,
                         help="offsets from -span to +span turns per joint (default 2)")
    command.add_argument("--threshold-deg", type=positive_float, default=1.0,
                         help="converged: every joint's steady-state RMS error below this "
                              "(default 1)")
    run_window(command, default_duration=20.0)
    command.add_argument("--switch-resolution", type=positive_float, default=1e-3, metavar="S",
                         help="witness switch resolution for these runs [s] (default 1e-3: "
                              "enough to classify, docs/studies.md)")
    cluster_options(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    scenario = scenario_of(args)
    offsets = offsets_grid(args.span_turns, args.points)
    missing, reason = 0, ""
    with output_lock(out):
        try:
            with dask_client(args.scheduler, args.workers) as client:
                rows = region(scenario, args.controller, client, span_turns=args.span_turns,
                              points=args.points, threshold_deg=args.threshold_deg,
                              switch_resolution_s=args.switch_resolution,
                              progress=None if args.quiet else RunCounter())
        except StudyInterrupted as stop:
            rows, missing, reason = stop.rows, stop.missing, stop.reason
        path = write_region(rows, args.controller, scenario.name, args.threshold_deg,
                            scenario.steady_state_from_s, out, initial_offset_deg(scenario),
                            offsets)
    if not missing:
        info(f"{sum(r['converged'] for r in rows)} of {len(rows)} initial offsets converge; "
             f"wrote {path}")
    return study_exit("the region map", rows, missing, reason, path)
