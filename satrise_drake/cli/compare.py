"""``satrise-drake compare``: every controller that applies, on one scenario: section VI's
table and figures."""

from __future__ import annotations

import json
import os

from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.cli.common import (
    ProgressBar,
    info,
    max_duration,
    out_option,
    quiet,
    run_window,
    scenario_changes,
    scenario_of,
    scenario_option,
    with_window,
)
from satrise_drake.cli.simulate import html_options, write_html
from satrise_drake.outputs.animation import check_html_geometry
from satrise_drake.outputs.comparison import write_comparison
from satrise_drake.outputs.files import check_output_file, check_output_path, output_lock
from satrise_drake.runs.compare import compare


def add_parser(commands):
    command = commands.add_parser(
        "compare", help="section VI: every controller that applies, table and figures")
    scenario_option(command)
    run_window(command)
    max_duration(command)
    scenario_changes(command)
    out_option(command)
    command.add_argument("--beside", metavar="NAME_OR_FILE",
                         help="also run this scenario and set its figures beside (default: "
                              "the scenario's reference_scenario; '' for none)")
    html_options(command, "also write one animation per controller: FILE's name with "
                          "-<controller> before its extension")
    quiet(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    html = None if args.html is None else check_output_file(args.html, "HTML file", inside=out)
    scenario = scenario_of(args, window=False)
    beside = scenario.reference_scenario if args.beside is None else args.beside
    reference_scenario = load_scenario(beside) if beside else None  # a bad name fails first
    scenario = with_window(args, scenario)
    if reference_scenario is not None:
        reference_scenario = reference_scenario.with_run_window(scenario.duration_s,
                                                                scenario.steady_state_from_s)

    def progress(name):
        if args.quiet:
            return None
        info(name)
        return ProgressBar()

    if html:
        check_html_geometry(scenario.model, scenario.model_options)
    with output_lock(out):
        comparison = compare(scenario, progress=progress)
        reference = (compare(reference_scenario, progress=progress)
                     if reference_scenario is not None else None)
        write_comparison(comparison, out, reference)
    print(json.dumps({"controllers": {n: r.summary.to_dict()
                                      for n, r in comparison.runs.items()},
                      "left_out": comparison.left_out}, indent=2))
    for name, why in comparison.left_out.items():
        info(f"left out {name}: {why}")
    if html:
        stem, ext = os.path.splitext(html)
        for name, result in comparison.runs.items():
            write_html(result, scenario, f"{stem}-{name}{ext or '.html'}", args.fps, args.quiet)
    failed = [f"{name}: {result.failure}" for name, result in comparison.runs.items()
              if result.failure]
    if failed:
        info(f"error: {'; '.join(failed)} (all_finite: false)")
        return 1
    return 0
