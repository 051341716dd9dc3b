"""``satrise-drake tune``: a baseline's gains by a seeded search, trials on Dask."""

from __future__ import annotations

from satrise_drake.assembly.gain_space import SPEEDS
from satrise_drake.assembly.registry import tunable_controllers
from satrise_drake.cli.common import (
    RunCounter,
    cluster_options,
    controller_option,
    info,
    out_option,
    positive_int,
    run_window,
    scenario_of,
    scenario_option,
)
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.study import write_tune
from satrise_drake.studies.cluster import dask_client
from satrise_drake.studies.tune import SAMPLERS, tune


def add_parser(commands):
    command = commands.add_parser("tune",
                                  help="a baseline's gains by a seeded search, trials on Dask")
    controller_option(command, required=True, choices=tunable_controllers())
    scenario_option(command, many=True)
    out_option(command)
    command.add_argument("--trials", type=positive_int, default=60, help="trials (default 60)")
    run_window(command, default_duration=20.0)
    command.add_argument("--seed", type=int, default=0,
                         help="seed of the Optuna samplers (default 0; the compass search has "
                              "none)")
    command.add_argument("--speed", choices=SPEEDS, default="rise",
                         help="loop-speed bound: the saturated RISE law's (default) or 1 kHz's")
    command.add_argument("--sampler", choices=SAMPLERS, default="compass",
                         help="compass search (default; deterministic, two trials at a time: "
                              "it derived the shipped gains), or Optuna's CMA-ES or TPE "
                              "(seeded, a trial per worker at a time)")
    cluster_options(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    scenarios = [scenario_of(args, name) for name in args.scenario]
    with output_lock(out):
        with dask_client(args.scheduler, args.workers) as client:
            workers = len(client.scheduler_info()["workers"])
            result = tune(args.controller, scenarios, client, trials=args.trials,
                          batch=workers, seed=args.seed, speed=args.speed, sampler=args.sampler,
                          duration_s=None,
                          progress=None if args.quiet else RunCounter("trials"))
        path = write_tune(result, out)
    if result.missing:
        info(f"error: the search {result.interrupted}: {result.missing} trials did not run; "
             f"wrote the {len(result.trials)} that did to {path.parent / 'tune.md'} (no "
             "gains.yaml)")
        return 130 if result.interrupted == "interrupted" else 1
    if not result.feasible:
        info(f"error: no trial of {len(result.trials)} was feasible; no gains.yaml (see {path})")
        return 1
    info(f"best of {len(result.trials)} trials: summed steady-state RMS error "
         f"{result.best_value:.5f} deg; wrote {path}")
    return 0
