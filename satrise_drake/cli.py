"""The ``satrise-drake`` command: a thin layer over functions that return data."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
import threading

from satrise_drake.assembly.controllers import controller_names, tunable_controllers
from satrise_drake.assembly.gain_space import SPEEDS
from satrise_drake.assembly.limits import LIMITS, Limits, check_runs
from satrise_drake.assembly.loop import BREAK_POINTS
from satrise_drake.assembly.planar_arm import FROM_P_DEFAULTS
from satrise_drake.assembly.scenario import DEFAULT_SCENARIO, load_scenario, shipped_scenarios
from satrise_drake.outputs.files import check_output_file, check_output_path, output_lock
from satrise_drake.studies.tune import SAMPLERS
from satrise_drake.systems.saturated_rise import SIGN_MODES

PROG = "satrise-drake"


class _TerminalBar:
    """A one-line bar on a terminal's stderr; silent elsewhere."""

    def __init__(self, stream=sys.stderr, width: int = 30):
        self._stream = stream
        self._width = width
        self._enabled = hasattr(stream, "isatty") and stream.isatty()

    def _draw(self, fraction: float, text: str) -> None:
        if not self._enabled:
            return
        fraction = min(1.0, fraction)
        filled = round(fraction * self._width)
        self._stream.write(f"\r[{'#' * filled}{'.' * (self._width - filled)}] {text}")
        if fraction >= 1.0:
            self._stream.write("\n")
        self._stream.flush()


class ProgressBar(_TerminalBar):
    """Simulated time: ``progress(t, duration)``."""

    def __call__(self, t: float, duration: float) -> None:
        self._draw(t / duration, f"{t:7.2f} / {duration:.2f} s simulated")


class RunCounter(_TerminalBar):
    """Finished runs: ``progress(done, total)``."""

    def __init__(self, what: str = "runs", stream=sys.stderr, width: int = 30):
        super().__init__(stream, width)
        self._what = what

    def __call__(self, done: int, total: int) -> None:
        if total:
            self._draw(done / total, f"{done} / {total} {self._what}")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1: {text!r}")
    return value


def _window_size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"(\d{2,5})x(\d{2,5})", text.strip())
    if not match or not all(100 <= int(v) <= 16384 for v in match.groups()):
        raise argparse.ArgumentTypeError(f"not WIDTHxHEIGHT in pixels, each 100 to 16384: "
                                         f"{text!r}")
    return int(match.group(1)), int(match.group(2))


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def _fps(text: str) -> float:
    value = _positive_float(text)
    if value > LIMITS.fps:
        raise argparse.ArgumentTypeError(f"at most {LIMITS.fps:g} frames per second: {text!r}")
    return value


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block) and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def max_duration(command) -> None:
    command.add_argument("--max-duration", type=_positive_float, default=LIMITS.duration_s,
                         metavar="S", help=f"refuse runs longer than this [s] (default "
                                           f"{LIMITS.duration_s:g})")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG, description="The saturated RISE controller (Fischer et al., TAC 2014) in Drake.")
    commands = parser.add_subparsers(dest="command", required=True)

    sim = commands.add_parser("simulate", help="run one scenario with one controller")
    sim.add_argument("--scenario", default=DEFAULT_SCENARIO,
                     help=f"shipped scenario name or YAML file (default {DEFAULT_SCENARIO}; "
                          f"shipped: {', '.join(shipped_scenarios())})")
    sim.add_argument("--controller", default="saturated-rise", choices=controller_names(),
                     help="controller name (default saturated-rise)")
    sim.add_argument("--duration", type=_positive_float, metavar="S",
                     help="simulated time [s] (default: the scenario's)")
    sim.add_argument("--steady-from", type=float, metavar="S",
                     help="steady state from this time [s] (default: the scenario's); it must "
                          "start within the run")
    max_duration(sim)
    sim.add_argument("--gains", metavar="FILE",
                     help="a gains file (as `tune` writes) applied to the scenario")
    sim.add_argument("--sign-mode", choices=SIGN_MODES,
                     help="saturated RISE: sgn(e2) as a witness-switched mode or evaluated "
                          "inside the derivative (default: the scenario's)")
    sim.add_argument("--out", required=True, metavar="DIR", help="output folder")
    sim.add_argument("--html", metavar="FILE",
                     help="also write a standalone Meshcat animation of the run (offline HTML)")
    sim.add_argument("--fps", type=_fps, default=30.0,
                     help="frames per second of the --html animation (default 30)")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")

    cmp_ = commands.add_parser("compare", help="section VI: all controllers, table and figures")
    cmp_.add_argument("--scenario", default=DEFAULT_SCENARIO,
                      help=f"shipped scenario name or YAML file (default {DEFAULT_SCENARIO})")
    cmp_.add_argument("--duration", type=_positive_float, metavar="S",
                      help="simulated time [s] (default: the scenario's)")
    cmp_.add_argument("--steady-from", type=float, metavar="S",
                      help="steady state from this time [s] (default: the scenario's)")
    max_duration(cmp_)
    cmp_.add_argument("--out", required=True, metavar="DIR", help="output folder")
    cmp_.add_argument("--gains", metavar="FILE",
                      help="a gains file (as `tune` writes) applied to the scenario")
    cmp_.add_argument("--beside", metavar="NAME_OR_FILE",
                      help="also run this scenario and set its figures beside "
                           "(default: the scenario's reference_scenario; '' for none)")
    cmp_.add_argument("--html", metavar="FILE",
                      help="also write one animation per controller: FILE's name with "
                           "-<controller> before its extension")
    cmp_.add_argument("--fps", type=_fps, default=30.0,
                      help="frames per second of the --html animations (default 30)")
    cmp_.add_argument("--quiet", action="store_true", help="no progress bar")

    rob = commands.add_parser("robustness", help="every controller on a matrix of perturbed cases")
    rob.add_argument("--cases", metavar="FILE",
                     help="a case list YAML (default: the shipped models/robustness.cases.yaml)")
    rob.add_argument("--out", required=True, metavar="DIR", help="output folder")
    rob.add_argument("--quiet", action="store_true", help="no progress lines")
    max_duration(rob)

    shot = commands.add_parser("screenshot", help="render an exported HTML file to PNG "
                                                   "in headless Chromium")
    shot.add_argument("html", metavar="FILE", help="the HTML file")
    shot.add_argument("--out", required=True, metavar="PNG", help="the PNG to write")
    shot.add_argument("--at", type=float, default=1.0, metavar="S",
                      help="seconds of animation to play before the picture (default 1)")
    shot.add_argument("--size", type=_window_size, default=(1000, 700), metavar="WxH",
                      help="the browser window in pixels (default 1000x700; a tall window "
                           "takes a whole page)")

    def cluster_options(command):
        command.add_argument("--max-runs", type=_positive_int, default=LIMITS.study_runs,
                             metavar="N", help=f"refuse a study of more runs (default "
                                               f"{LIMITS.study_runs:,})")
        command.add_argument("--scheduler", metavar="ADDRESS",
                             help="an existing Dask scheduler (tcp://host:port); default: a "
                                  "LocalCluster started and stopped by this command")
        command.add_argument("--workers", type=_positive_int, metavar="N",
                             help="LocalCluster worker processes (default: one per core)")
        command.add_argument("--quiet", action="store_true", help="no progress bar")

    swp = commands.add_parser("sweep", help="a Monte Carlo or grid study on Dask")
    swp.add_argument("--config", required=True, metavar="FILE", help="the sweep YAML file")
    swp.add_argument("--out", required=True, metavar="DIR", help="output folder")
    cluster_options(swp)

    tun = commands.add_parser("tune", help="a baseline's gains by a seeded search, trials on Dask")
    tun.add_argument("--controller", required=True, choices=tunable_controllers())
    tun.add_argument("--scenario", nargs="+", default=[DEFAULT_SCENARIO], metavar="NAME_OR_FILE",
                     help="one or more scenarios; the objective sums over them")
    tun.add_argument("--out", required=True, metavar="DIR", help="output folder")
    tun.add_argument("--trials", type=_positive_int, default=60, help="trials (default 60)")
    tun.add_argument("--duration", type=_positive_float, default=20.0, metavar="S",
                     help="simulated time per trial [s] (default 20)")
    tun.add_argument("--steady-from", type=float, metavar="S",
                     help="steady state from this time [s] (default: the scenario's, 10)")
    tun.add_argument("--seed", type=int, default=0,
                     help="seed of the Optuna samplers (default 0; the compass search has none)")
    tun.add_argument("--speed", choices=SPEEDS, default="rise",
                     help="loop-speed bound: the saturated RISE law's (default) or 1 kHz's")
    tun.add_argument("--sampler", choices=SAMPLERS, default="compass",
                     help="compass search (default; deterministic, two trials at a time: it "
                          "derived the shipped gains), or Optuna's CMA-ES or TPE (seeded, a "
                          "trial per worker at a time)")
    cluster_options(tun)

    reg = commands.add_parser("region", help="the empirical region of attraction")
    reg.add_argument("--controller", required=True, choices=controller_names())
    reg.add_argument("--scenario", default=DEFAULT_SCENARIO, metavar="NAME_OR_FILE")
    reg.add_argument("--out", required=True, metavar="DIR", help="output folder")
    reg.add_argument("--points", type=_positive_int, default=9,
                     help="grid points per joint (default 9)")
    reg.add_argument("--span-turns", type=_positive_float, default=2.0,
                     help="offsets from -span to +span turns per joint (default 2)")
    reg.add_argument("--threshold-deg", type=_positive_float, default=1.0,
                     help="converged: every joint's steady-state RMS error below this (default 1)")
    reg.add_argument("--duration", type=_positive_float, default=20.0, metavar="S",
                     help="simulated time per run [s] (default 20)")
    reg.add_argument("--steady-from", type=float, metavar="S",
                     help="steady state from this time [s] (default: the scenario's, 10)")
    reg.add_argument("--switch-resolution", type=_positive_float, default=1e-3, metavar="S",
                     help="witness switch resolution for these runs [s] (default 1e-3: enough "
                          "to classify, docs/studies.md)")
    cluster_options(reg)

    mar = commands.add_parser(
        "margins", help="loop margins of a scenario, linearised from its Drake diagram")
    mar.add_argument("--scenario", default=DEFAULT_SCENARIO, metavar="NAME_OR_FILE",
                     help=f"shipped scenario name or YAML file (default {DEFAULT_SCENARIO})")
    mar.add_argument("--controller", default="saturated-rise", choices=controller_names(),
                     help="controller name (default saturated-rise)")
    mar.add_argument("--gains", metavar="FILE",
                     help="a gains file (as `tune` writes) applied to the scenario")
    mar.add_argument("--break-at", choices=BREAK_POINTS, default="torque",
                     help="where the loop is broken: the plant's torque input (default), "
                          "the controller's output (before M_hat(q)) or the measured state")
    mar.add_argument("--points", type=_positive_int, default=12,
                     help="operating points over one period of the desired trajectory "
                          "(default 12)")
    mar.add_argument("--without-friction", action="store_true",
                     help="linearise the arm without its friction (the paper's analysis)")
    mar.add_argument("--out", required=True, metavar="DIR", help="output folder")
    mar.add_argument("--quiet", action="store_true", help="no progress bar")
    max_duration(mar)

    urdf = commands.add_parser(
        "urdf", help="write the URDF of a planar two-link arm given by (p1, p2, p3) or by its "
                     "links")
    urdf.add_argument("--p", nargs=3, type=float, metavar=("P1", "P2", "P3"),
                      help="the lumped inertias of M(q) = [[p1 + 2 p3 c2, p2 + p3 c2], "
                           "[p2 + p3 c2, p2]] [kg m^2]; the links follow from --l1, --l2, "
                           "--m1, --m2, --lc1")
    for name, what in (("l1", "link 1's length [m]"), ("l2", "link 2's length [m], visuals only"),
                       ("m1", "link 1's mass [kg]"), ("m2", "link 2's mass [kg]"),
                       ("lc1", "link 1's centre of mass from joint 1 [m]")):
        urdf.add_argument(f"--{name}", type=float, metavar="X",
                          help=f"with --p: {what} (default {FROM_P_DEFAULTS[name]:g}, the "
                               "shipped arm's)")
    urdf.add_argument("--masses", nargs=2, type=float, metavar=("M1", "M2"),
                      help="the links' masses [kg] (with --lengths, --com, --inertias)")
    urdf.add_argument("--lengths", nargs=2, type=float, metavar=("L1", "L2"),
                      help="the links' lengths [m]")
    urdf.add_argument("--com", nargs=2, type=float, metavar=("LC1", "LC2"),
                      help="each link's centre of mass from its joint, along the link [m]")
    urdf.add_argument("--inertias", nargs=2, type=float, metavar=("I1", "I2"),
                      help="each link's inertia about its centre of mass and the joint axis "
                           "[kg m^2]")
    for link in (1, 2):
        urdf.add_argument(f"--moments{link}", nargs=2, type=float, metavar=("IXX", "IYY"),
                          help=f"link {link}'s other principal moments about its centre of "
                               "mass, along and across the link [kg m^2] (default: a flat "
                               "link's, 0.10 and 0.95 times its inertia about z)")
    urdf.add_argument("--name", default="planar_two_link_arm", help="the robot's name")
    urdf.add_argument("--out", required=True, metavar="FILE.urdf", help="the URDF to write")

    commands.add_parser("scenarios", help="list the shipped scenarios")
    return parser


def _scenario_with_gains(name: str, gains_file: str | None):
    from satrise_drake.assembly.scenario import apply_overrides, load_gains_file

    scenario = load_scenario(name)
    if gains_file:
        scenario = apply_overrides(scenario, load_gains_file(gains_file))
    return scenario


def _study_exit(what: str, rows: list[dict], missing: int, reason: str, path) -> int:
    """The exit code of a study that wrote ``path``: 130 if interrupted, 1 if any run did not
    finish, else 0; one line on stderr for each of the first two."""
    failed = sum(r.get("status") != "ok" for r in rows)
    if missing:
        print(f"{PROG}: error: {what} {reason}: {missing} runs did not finish; wrote the "
              f"{len(rows)} that did to {path}", file=sys.stderr)
        return 130 if reason == "interrupted" else 1
    if failed:
        print(f"{PROG}: error: {failed} of {len(rows)} runs did not finish ok (their rows say "
              f"why); wrote {path}", file=sys.stderr)
        return 1
    return 0


def _sweep(args) -> int:
    import time

    from satrise_drake.outputs.study import write_sweep
    from satrise_drake.studies.cluster import StudyInterrupted, dask_client
    from satrise_drake.studies.sweep import check_sweep_config, load_sweep_config, run_sweep

    out = check_output_path(args.out)
    config = load_sweep_config(args.config)
    base = check_sweep_config(config)
    start = time.perf_counter()
    missing, reason, workers = 0, "", None
    with output_lock(out):
        try:
            with dask_client(args.scheduler, args.workers) as client:
                workers = len(client.scheduler_info()["workers"])
                rows = run_sweep(config, client, None if args.quiet else RunCounter(), base=base)
        except StudyInterrupted as stop:
            rows, missing, reason = stop.rows, stop.missing, stop.reason
        wall = time.perf_counter() - start
        table = write_sweep(rows, config, base.actuator_limits_nm, out, wall, workers, missing)
    if not missing:
        bad = sum(r["status"] != "ok" for r in rows)
        print(f"{PROG}: {len(rows)} runs in {wall:.0f} s on {workers} workers "
              f"({60 * len(rows) / wall:.1f} per minute); {bad} did not finish; wrote {table} "
              f"and {os.path.join(out, 'sweep.md')}", file=sys.stderr)
    return _study_exit("the sweep", rows, missing, reason, table)


def _tune(args) -> int:
    from satrise_drake.outputs.study import write_tune
    from satrise_drake.studies.cluster import dask_client
    from satrise_drake.studies.tune import tune

    out = check_output_path(args.out)
    check_runs(args.trials * len(args.scenario), "the search")
    scenarios = [load_scenario(name) for name in args.scenario]
    with output_lock(out):
        with dask_client(args.scheduler, args.workers) as client:
            workers = len(client.scheduler_info()["workers"])
            result = tune(args.controller, scenarios, client, trials=args.trials, batch=workers,
                          seed=args.seed, speed=args.speed, duration_s=args.duration,
                          steady_state_from_s=args.steady_from, sampler=args.sampler,
                          progress=None if args.quiet else RunCounter("trials"))
        path = write_tune(result, out)
    if result.missing:
        print(f"{PROG}: error: the search {result.interrupted}: {result.missing} trials did not "
              f"run; wrote the {len(result.trials)} that did to {path}", file=sys.stderr)
        return 130 if result.interrupted == "interrupted" else 1
    if not result.feasible:
        print(f"{PROG}: error: no trial of {len(result.trials)} was feasible; no gains.yaml "
              f"(see {path})", file=sys.stderr)
        return 1
    print(f"{PROG}: best of {len(result.trials)} trials: summed steady-state RMS error "
          f"{result.best_value:.5f} deg; wrote {path}", file=sys.stderr)
    return 0


def _region(args) -> int:
    from satrise_drake.outputs.study import write_region
    from satrise_drake.studies.cluster import StudyInterrupted, dask_client
    from satrise_drake.studies.region import initial_offset_deg, offsets_grid, region

    out = check_output_path(args.out)
    check_runs(args.points ** 2, "the region map")
    scenario = load_scenario(args.scenario)
    offsets = offsets_grid(args.span_turns, args.points)
    missing, reason = 0, ""
    with output_lock(out):
        try:
            with dask_client(args.scheduler, args.workers) as client:
                rows = region(scenario, args.controller, client, span_turns=args.span_turns,
                              points=args.points, threshold_deg=args.threshold_deg,
                              duration_s=args.duration, steady_state_from_s=args.steady_from,
                              switch_resolution_s=args.switch_resolution,
                              progress=None if args.quiet else RunCounter())
        except StudyInterrupted as stop:
            rows, missing, reason = stop.rows, stop.missing, stop.reason
        steady = scenario.steady_state_from_s if args.steady_from is None else args.steady_from
        path = write_region(rows, args.controller, scenario.name, args.threshold_deg, steady,
                            out, initial_offset_deg(scenario), offsets)
    if not missing:
        print(f"{PROG}: {sum(r['converged'] for r in rows)} of {len(rows)} initial offsets "
              f"converge; wrote {path}", file=sys.stderr)
    return _study_exit("the region map", rows, missing, reason, path)


def _simulate(args) -> int:
    from satrise_drake.outputs.report import write_run
    from satrise_drake.runs.simulate import simulate

    out = check_output_path(args.out)
    html = None if args.html is None else check_output_file(args.html, "HTML file", inside=out)
    scenario = _scenario_with_gains(args.scenario, args.gains)
    scenario = scenario.with_run_window(args.duration, args.steady_from)
    if args.sign_mode:
        scenario.saturated_rise.sign_mode = args.sign_mode
    progress = None if args.quiet else ProgressBar()
    with output_lock(out):
        run = simulate(scenario, args.controller, progress=progress)
        write_run(run, out, scenario.torque_limits_nm)
    print(json.dumps(run.summary.to_dict(), indent=2))
    if html:
        _write_html(run, scenario, html, args.fps, args.quiet)
    if not args.quiet:
        stats = run.stats
        print(f"{PROG}: {run.summary.duration_s:g} s simulated in {run.summary.wall_time_s:.1f} s; "
              f"{stats['integrator_steps']} steps, {stats['derivative_evaluations']} derivative "
              f"evaluations, {stats['step_size_rejections']} step rejections; wrote {args.out}",
              file=sys.stderr)
    if run.failure:
        print(f"{PROG}: error: {run.failure} (summary says all_finite: false)", file=sys.stderr)
        return 1
    return 0


def _write_html(run, scenario, path, fps, quiet) -> None:
    from satrise_drake.outputs.animation import export_run_html

    export = export_run_html(run, scenario.model, path, scenario.torque_limits_nm, fps=fps)
    if not quiet:
        print(f"{PROG}: wrote {export.path} ({export.size_bytes / 1e6:.1f} MB, "
              f"{export.frames} frames at {export.fps:g} fps)", file=sys.stderr)


def _screenshot(args) -> int:
    from satrise_drake.outputs.browser import screenshot_html

    print(screenshot_html(args.html, args.out, at_s=args.at, size=args.size))
    return 0


def _robustness(args) -> int:
    from satrise_drake.outputs.robustness import write_robustness
    from satrise_drake.runs.robustness import load_cases, robustness

    out = check_output_path(args.out)
    cases = load_cases(args.cases)

    def progress(case, controller):
        if not args.quiet:
            print(f"{PROG}: {case}: {controller}", file=sys.stderr)

    with output_lock(out):
        results = robustness(cases, progress=progress)
        write_robustness(results, out)
    failed = [f"{r.case.name}/{name}" for r in results for name, run in r.runs.items()
              if not run.summary.all_finite] + [f"{r.case.name}/{name} (refused)"
                                                for r in results for name in r.refused]
    for result in results:
        print(f"{result.case.name}: best {result.best()}")
    if failed:
        print(f"{PROG}: error: runs that did not complete: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _compare(args) -> int:
    from satrise_drake.outputs.comparison import write_comparison
    from satrise_drake.runs.compare import compare

    out = check_output_path(args.out)
    html = None if args.html is None else check_output_file(args.html, "HTML file", inside=out)
    scenario = _scenario_with_gains(args.scenario, args.gains)
    beside = scenario.reference_scenario if args.beside is None else args.beside
    reference_scenario = load_scenario(beside) if beside else None  # bad names fail first
    scenario = scenario.with_run_window(args.duration, args.steady_from)
    if reference_scenario is not None:
        reference_scenario = reference_scenario.with_run_window(scenario.duration_s,
                                                                scenario.steady_state_from_s)

    def progress(name):
        if args.quiet:
            return None
        print(f"{PROG}: {name}", file=sys.stderr)
        return ProgressBar()

    with output_lock(out):
        runs = compare(scenario, progress=progress)
        reference, reference_name = None, ""
        if reference_scenario is not None:
            reference_name = reference_scenario.name
            reference = compare(reference_scenario, progress=progress)
        write_comparison(runs, out, scenario.name, scenario.torque_limits_nm, reference,
                         reference_name)
    print(json.dumps({"controllers": {n: r.summary.to_dict() for n, r in runs.items()}}, indent=2))
    if html:
        stem, ext = os.path.splitext(html)
        for name, run in runs.items():
            _write_html(run, scenario, f"{stem}-{name}{ext or '.html'}", args.fps, args.quiet)
    failed = [f"{name}: {run.failure}" for name, run in runs.items() if run.failure]
    if failed:
        print(f"{PROG}: error: {'; '.join(failed)} (all_finite: false)", file=sys.stderr)
        return 1
    return 0


def _scenarios(args) -> int:
    for name, path in shipped_scenarios().items():
        print(f"{name}\t{path}")
    return 0


def _planar_arm(args):
    """The arm the ``urdf`` command's options describe: by ``--p`` or by its links."""
    from satrise_drake.assembly.planar_arm import PlanarTwoLinkArm

    links = {"--masses": args.masses, "--lengths": args.lengths, "--com": args.com,
             "--inertias": args.inertias}
    convention = {name: getattr(args, name) for name in FROM_P_DEFAULTS
                  if getattr(args, name) is not None}
    moments = {"I1_xx_yy": args.moments1, "I2_xx_yy": args.moments2}
    if args.p is not None:
        given = [option for option, value in links.items() if value is not None]
        if given:
            raise ValueError(f"{given[0]} describes the links, --p the lumped inertias: give "
                             "one (with --p, the links follow from --l1, --l2, --m1, --m2, "
                             "--lc1)")
        return PlanarTwoLinkArm.from_p(*args.p, **convention, **moments)
    if convention:
        raise ValueError(f"--{min(convention)} goes with --p; with --masses, --lengths, --com "
                         "and --inertias the links are given whole")
    missing = [option for option, value in links.items() if value is None]
    if len(missing) == len(links):
        raise ValueError("give --p P1 P2 P3, or the links: --masses, --lengths, --com and "
                         "--inertias")
    if missing:
        raise ValueError(f"the links need {', '.join(missing)} too (or give --p P1 P2 P3)")
    (m1, m2), (l1, l2), (lc1, lc2), (i1, i2) = links.values()
    return PlanarTwoLinkArm(m1=m1, m2=m2, l1=l1, l2=l2, lc1=lc1, lc2=lc2, I1=i1, I2=i2,
                            **moments)


def _urdf(args) -> int:
    from satrise_drake.assembly.planar_arm import planar_arm_urdf
    from satrise_drake.outputs.files import atomic_write_text

    out = check_output_file(args.out, "URDF file")
    if not out.endswith(".urdf"):
        raise ValueError(f"URDF file {out!r} must end in .urdf (Drake's parser reads a model "
                         "by its extension)")
    arm = _planar_arm(args)
    atomic_write_text(out, planar_arm_urdf(arm, name=args.name))
    print("\n".join(arm.describe()))
    print(f"{PROG}: wrote {out}", file=sys.stderr)
    return 0


def _margins(args) -> int:
    from satrise_drake.outputs.margins import write_margins
    from satrise_drake.runs.margins import require_control, scenario_margins

    require_control()
    out = check_output_path(args.out)
    scenario = _scenario_with_gains(args.scenario, args.gains)
    if args.points > 1000:
        raise ValueError(f"--points {args.points} is above the limit of 1000")
    progress = None if args.quiet else RunCounter("operating points")
    with output_lock(out):
        result = scenario_margins(scenario, args.controller, break_at=args.break_at,
                                  points=args.points, without_friction=args.without_friction,
                                  progress=progress)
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
    print(f"{PROG}: linearised at {len(result.times)} points ({unstable} unstable); wrote "
          f"{out}", file=sys.stderr)
    return 0


COMMANDS = {"simulate": _simulate, "compare": _compare, "screenshot": _screenshot,
            "robustness": _robustness, "sweep": _sweep, "tune": _tune, "region": _region,
            "margins": _margins, "urdf": _urdf, "scenarios": _scenarios}


def _terminate(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends a command as SIGINT does: nothing half-written


def main(argv: list[str] | None = None) -> int:
    vars(LIMITS).update(vars(Limits()))  # the defaults, whatever an earlier call here set
    args = _parser().parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    try:
        if getattr(args, "max_duration", None):
            LIMITS.duration_s = args.max_duration
        if getattr(args, "max_runs", None):
            LIMITS.study_runs = args.max_runs
        return COMMANDS[args.command](args)
    except ValueError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
