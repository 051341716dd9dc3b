"""The ``satrise-drake`` command: a thin layer over functions that return data."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from satrise_drake.assembly.controllers import controller_names, tunable_controllers
from satrise_drake.assembly.gain_space import SPEEDS
from satrise_drake.assembly.scenario import DEFAULT_SCENARIO, load_scenario, shipped_scenarios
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


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block) and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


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
    sim.add_argument("--gains", metavar="FILE",
                     help="a gains file (as `tune` writes) applied to the scenario")
    sim.add_argument("--sign-mode", choices=SIGN_MODES,
                     help="saturated RISE: sgn(e2) as a witness-switched mode or evaluated "
                          "inside the derivative (default: the scenario's)")
    sim.add_argument("--out", required=True, metavar="DIR", help="output folder")
    sim.add_argument("--html", metavar="FILE",
                     help="also write a standalone Meshcat animation of the run (offline HTML)")
    sim.add_argument("--fps", type=_positive_float, default=30.0,
                     help="frames per second of the --html animation (default 30)")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")

    cmp_ = commands.add_parser("compare", help="section VI: all controllers, table and figures")
    cmp_.add_argument("--scenario", default=DEFAULT_SCENARIO,
                      help=f"shipped scenario name or YAML file (default {DEFAULT_SCENARIO})")
    cmp_.add_argument("--duration", type=_positive_float, metavar="S",
                      help="simulated time [s] (default: the scenario's)")
    cmp_.add_argument("--out", required=True, metavar="DIR", help="output folder")
    cmp_.add_argument("--gains", metavar="FILE",
                      help="a gains file (as `tune` writes) applied to the scenario")
    cmp_.add_argument("--beside", metavar="NAME_OR_FILE",
                      help="also run this scenario and set its figures beside "
                           "(default: the scenario's reference_scenario; '' for none)")
    cmp_.add_argument("--html", metavar="FILE",
                      help="also write one animation per controller: FILE's name with "
                           "-<controller> before its extension")
    cmp_.add_argument("--fps", type=_positive_float, default=30.0,
                      help="frames per second of the --html animations (default 30)")
    cmp_.add_argument("--quiet", action="store_true", help="no progress bar")

    rob = commands.add_parser("robustness", help="every controller on a matrix of perturbed cases")
    rob.add_argument("--cases", metavar="FILE",
                     help="a case list YAML (default: the shipped models/robustness.cases.yaml)")
    rob.add_argument("--out", required=True, metavar="DIR", help="output folder")
    rob.add_argument("--quiet", action="store_true", help="no progress lines")

    shot = commands.add_parser("screenshot", help="render an exported HTML file to PNG "
                                                   "in headless Chromium")
    shot.add_argument("html", metavar="FILE", help="the HTML file")
    shot.add_argument("--out", required=True, metavar="PNG", help="the PNG to write")
    shot.add_argument("--at", type=float, default=1.0, metavar="S",
                      help="seconds of animation to play before the picture (default 1)")

    def cluster_options(command):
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
                          "to classify, README 'Studies')")
    cluster_options(reg)

    commands.add_parser("scenarios", help="list the shipped scenarios")
    return parser


def _scenario_with_gains(name: str, gains_file: str | None):
    from satrise_drake.assembly.scenario import apply_overrides, load_gains_file

    scenario = load_scenario(name)
    if gains_file:
        scenario = apply_overrides(scenario, load_gains_file(gains_file))
    return scenario


def _sweep(args) -> int:
    import time

    from satrise_drake.outputs.study import write_sweep
    from satrise_drake.studies.cluster import dask_client
    from satrise_drake.studies.sweep import check_sweep_config, load_sweep_config, run_sweep

    config = load_sweep_config(args.config)
    base = check_sweep_config(config)
    start = time.perf_counter()
    with dask_client(args.scheduler, args.workers) as client:
        workers = len(client.scheduler_info()["workers"])
        rows = run_sweep(config, client, None if args.quiet else RunCounter(), base=base)
    wall = time.perf_counter() - start
    table = write_sweep(rows, config, base.actuator_limits_nm, args.out, wall, workers)
    bad = [r for r in rows if r["status"] != "ok"]
    print(f"{PROG}: {len(rows)} runs in {wall:.0f} s on {workers} workers "
          f"({60 * len(rows) / wall:.1f} per minute); {len(bad)} did not finish; wrote {table} "
          f"and {os.path.join(args.out, 'sweep.md')}", file=sys.stderr)
    return 0


def _tune(args) -> int:
    from satrise_drake.outputs.study import write_tune
    from satrise_drake.studies.cluster import dask_client
    from satrise_drake.studies.tune import tune

    scenarios = [load_scenario(name) for name in args.scenario]
    with dask_client(args.scheduler, args.workers) as client:
        workers = len(client.scheduler_info()["workers"])
        result = tune(args.controller, scenarios, client, trials=args.trials, batch=workers,
                      seed=args.seed, speed=args.speed, duration_s=args.duration,
                      steady_state_from_s=args.steady_from, sampler=args.sampler,
                      progress=None if args.quiet else RunCounter("trials"))
    path = write_tune(result, args.out)
    print(f"{PROG}: best of {len(result.trials)} trials: summed steady-state RMS error "
          f"{result.best_value:.5f} deg; wrote {path}", file=sys.stderr)
    return 0


def _region(args) -> int:
    from satrise_drake.outputs.study import write_region
    from satrise_drake.studies.cluster import dask_client
    from satrise_drake.studies.region import initial_offset_deg, region

    scenario = load_scenario(args.scenario)
    with dask_client(args.scheduler, args.workers) as client:
        rows = region(scenario, args.controller, client, span_turns=args.span_turns,
                      points=args.points, threshold_deg=args.threshold_deg,
                      duration_s=args.duration, steady_state_from_s=args.steady_from,
                      switch_resolution_s=args.switch_resolution,
                      progress=None if args.quiet else RunCounter())
    steady = scenario.steady_state_from_s if args.steady_from is None else args.steady_from
    path = write_region(rows, args.controller, scenario.name, args.threshold_deg, steady,
                        args.out, initial_offset_deg(scenario))
    print(f"{PROG}: {sum(r['converged'] for r in rows)} of {len(rows)} initial offsets "
          f"converge; wrote {path}", file=sys.stderr)
    return 0


def _simulate(args) -> int:
    from satrise_drake.outputs.report import write_run
    from satrise_drake.runs.simulate import simulate

    scenario = _scenario_with_gains(args.scenario, args.gains)
    if args.sign_mode:
        scenario.saturated_rise.sign_mode = args.sign_mode
    progress = None if args.quiet else ProgressBar()
    run = simulate(scenario, args.controller, duration_s=args.duration, progress=progress)
    write_run(run, args.out, scenario.torque_limits_nm)
    print(json.dumps(run.summary.to_dict(), indent=2))
    if args.html:
        _write_html(run, scenario, args.html, args.fps, args.quiet)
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

    print(screenshot_html(args.html, args.out, at_s=args.at))
    return 0


def _robustness(args) -> int:
    from satrise_drake.outputs.robustness import write_robustness
    from satrise_drake.runs.robustness import load_cases, robustness

    cases = load_cases(args.cases)

    def progress(case, controller):
        if not args.quiet:
            print(f"{PROG}: {case}: {controller}", file=sys.stderr)

    results = robustness(cases, progress=progress)
    write_robustness(results, args.out)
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

    scenario = _scenario_with_gains(args.scenario, args.gains)

    def progress(name):
        if args.quiet:
            return None
        print(f"{PROG}: {name}", file=sys.stderr)
        return ProgressBar()

    beside = scenario.reference_scenario if args.beside is None else args.beside
    reference_scenario = load_scenario(beside) if beside else None  # Bad names fail first.
    runs = compare(scenario, duration_s=args.duration, progress=progress)
    reference, reference_name = None, ""
    if reference_scenario is not None:
        reference_name = reference_scenario.name
        reference = compare(reference_scenario, duration_s=args.duration, progress=progress)
    write_comparison(runs, args.out, scenario.name, scenario.torque_limits_nm, reference,
                     reference_name)
    print(json.dumps({"controllers": {n: r.summary.to_dict() for n, r in runs.items()}}, indent=2))
    if args.html:
        stem, ext = os.path.splitext(args.html)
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


COMMANDS = {"simulate": _simulate, "compare": _compare, "screenshot": _screenshot,
            "robustness": _robustness, "sweep": _sweep, "tune": _tune, "region": _region,
            "scenarios": _scenarios}


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except ValueError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
