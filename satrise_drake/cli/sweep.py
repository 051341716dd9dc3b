"""``satrise-drake sweep``: a Monte Carlo or grid study on Dask."""

from __future__ import annotations

import os
import time

from satrise_drake.cli.common import RunCounter, cluster_options, info, out_option
from satrise_drake.cli.studies_exit import study_exit
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.study import write_sweep
from satrise_drake.studies.cluster import StudyInterrupted, dask_client
from satrise_drake.studies.sweep import load_sweep_config, run_sweep


def add_parser(commands):
    command = commands.add_parser("sweep", help="a Monte Carlo or grid study on Dask")
    command.add_argument("--config", required=True, metavar="FILE", help="the sweep YAML file")
    out_option(command)
    cluster_options(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    config, base = load_sweep_config(args.config)
    start = time.perf_counter()
    missing, reason, workers = 0, "", None
    with output_lock(out):
        try:
            with dask_client(args.scheduler, args.workers) as client:
                workers = len(client.scheduler_info()["workers"])
                rows = run_sweep(config, base, client, None if args.quiet else RunCounter())
        except StudyInterrupted as stop:
            rows, missing, reason = stop.rows, stop.missing, stop.reason
        wall = time.perf_counter() - start
        table = write_sweep(rows, config, base.actuator_limits_nm, out, wall, workers, missing)
    if not missing:
        bad = sum(r["status"] != "ok" for r in rows)
        info(f"{len(rows)} runs in {wall:.0f} s on {workers} workers "
             f"({60 * len(rows) / wall:.1f} per minute); {bad} did not finish; wrote {table} "
             f"and {os.path.join(out, 'sweep.md')}")
    return study_exit("the sweep", rows, missing, reason, table)
