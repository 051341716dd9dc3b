"""``satrise-drake simulate``: one scenario with one controller."""

from __future__ import annotations

import json

from satrise_drake.cli.common import (
    ProgressBar,
    controller_option,
    fps,
    info,
    max_duration,
    out_option,
    quiet,
    run_window,
    scenario_changes,
    scenario_of,
    scenario_option,
)
from satrise_drake.outputs.animation import check_html_geometry, export_run_html
from satrise_drake.outputs.files import check_output_file, check_output_path, output_lock
from satrise_drake.outputs.report import write_run
from satrise_drake.runs.simulate import simulate


def add_parser(commands):
    command = commands.add_parser("simulate", help="run one scenario with one controller")
    scenario_option(command)
    controller_option(command)
    run_window(command)
    max_duration(command)
    scenario_changes(command)
    out_option(command)
    html_options(command, "also write a standalone Meshcat animation of the run (offline HTML)")
    quiet(command)
    return command


def html_options(command, what: str) -> None:
    command.add_argument("--html", metavar="FILE", help=what)
    command.add_argument("--fps", type=fps, default=30.0,
                         help="frames per second of the --html animation (default 30)")


def write_html(run, scenario, path, frames_per_second, quiet_) -> None:
    export = export_run_html(run, scenario.model, path, scenario.torque_limits_nm,
                             fps=frames_per_second, options=scenario.model_options)
    if not quiet_:
        info(f"wrote {export.path} ({export.size_bytes / 1e6:.1f} MB, {export.frames} frames at "
             f"{export.fps:g} fps)")


def run(args) -> int:
    out = check_output_path(args.out)
    html = None if args.html is None else check_output_file(args.html, "HTML file", inside=out)
    scenario = scenario_of(args)
    if html:
        check_html_geometry(scenario.model, scenario.model_options)
    with output_lock(out):
        result = simulate(scenario, args.controller,
                          progress=None if args.quiet else ProgressBar())
        write_run(result, out, scenario.torque_limits_nm)
    print(json.dumps(result.summary.to_dict(), indent=2))
    for line in result.summary.model_notes:
        info(f"model: {line}")
    held = [f"{name} ({100 * share:.3g} %)" for name, share in
            zip(result.summary.joint_names, result.summary.saturated_fraction) if share > 0.05]
    if held and not args.quiet:
        info(f"at the law's bound gamma1 for more than 5 % of the steady state: "
             f"{', '.join(held)} (a loop held there does not track by feedback; "
             "satrise-drake design proposes gains from the arm)")
    if html:
        write_html(result, scenario, html, args.fps, args.quiet)
    if not args.quiet:
        stats = result.stats
        info(f"{result.summary.duration_s:g} s simulated in {result.summary.wall_time_s:.1f} s; "
             f"{stats['integrator_steps']} steps, {stats['derivative_evaluations']} derivative "
             f"evaluations, {stats['step_size_rejections']} step rejections; wrote {args.out}")
    if result.failure:
        info(f"error: {result.failure} (summary says all_finite: false)")
        return 1
    return 0
