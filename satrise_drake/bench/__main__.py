"""``python -m satrise_drake.bench``: the speed benchmark (see ``variants.py``).

Runs the paper scenario (30 s, saturated RISE) as each variant, one after another in this
process, and writes ``results.json`` and ``results.md`` to ``--out`` (default ``out/bench``
under the working directory; the documentation's "Performance" page reads those of
``--out docs/results/bench``, docs/results/manifest.yaml).
Times are reported as ratios to the peer's, measured in the same run: the machine is shared,
so absolute times wander, ratios much less.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from satrise_drake.assembly.arm import installed_packages
from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.bench.arms import ARM_DURATION_S, arm_lines, arm_table, arm_targets
from satrise_drake.bench.costs import (
    controller_cost_us,
    loop_breakdown_us,
    loop_derivative_cost_us,
)
from satrise_drake.bench.variants import (
    DRAKE_VARIANTS,
    measure_drake,
    measure_peer,
    reference_e1,
)
from satrise_drake.outputs.files import atomic_write_text
from satrise_drake.studies.cluster import dask_client, run_tasks
from satrise_drake.studies.parameters import Parameter
from satrise_drake.studies.sweep import SweepConfig, check_sweep_config, sweep_tasks

# Where the results go unless --out says.
DEFAULT_OUT = "out/bench"
# Beside --out: the benchmark of commit 4fbc3e2, before the loop's surroundings moved to C++.
PREVIOUS = "results-4fbc3e2.json"


def machine() -> dict:
    """What the figures were measured on."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import scipy  # the bench extra: the peer's solver

    try:
        drake = importlib.metadata.version("drake")
    except importlib.metadata.PackageNotFoundError:
        drake = "unknown"
    return {"cpu": cpu, "cores": os.cpu_count(), "system": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "drake": drake}


THROUGHPUT_CASES = 4
THROUGHPUT_DURATION_S = 5.0


def sweep_throughput(scenario_name: str, cases: int = THROUGHPUT_CASES,
                     duration_s: float = THROUGHPUT_DURATION_S) -> dict:
    """Runs per minute of one small sweep (``cases`` random initial conditions x the three
    controllers, ``duration_s`` each) on a LocalCluster of 1 and of 2 workers; the
    clusters' start-up is not timed."""

    config = SweepConfig(base=scenario_name, duration_s=duration_s,
                         steady_state_from_s=duration_s / 2, samples=cases, seed=1, parameters=[
                             Parameter(path="initial_position_deg[0]", uniform=[180.0, 540.0]),
                             Parameter(path="initial_position_deg[1]", uniform=[-360.0, 0.0])])
    tasks = sweep_tasks(config, check_sweep_config(config))
    out = {"runs": len(tasks), "run_duration_s": duration_s}
    for workers in (1, 2):
        with dask_client(workers=workers) as client:
            client.run(lambda: None)  # the workers are up
            start = time.perf_counter()
            rows = run_tasks(client, tasks)
            wall = time.perf_counter() - start
        out[f"runs_per_minute_{workers}"] = 60 * len(rows) / wall
        out[f"ok_{workers}"] = sum(r["status"] == "ok" for r in rows)
    out["ratio"] = out["runs_per_minute_2"] / out["runs_per_minute_1"]
    return out


def _variant_table(results: dict) -> list[str]:
    peer_time = results["peer_wall_time_s"]
    lines = [
        ("| variant | settings | wall [s] | real-time factor | time / peer | steps | "
         "derivative evaluations | switch events | max e1 deviation [deg] |"),
        "|---|---|---|---|---|---|---|---|---|",
    ]
    matched = results["variants"][-1]
    for row in results["variants"] + results["peer_ladder"]:
        name = row["variant"] + (" (matched)" if row is matched else "")
        switches = row["switch_events"]
        lines.append(
            f"| {name} | {row['settings']} | {row['wall_time_s']:.1f} | "
            f"{row['real_time_factor']:.2f} | {row['wall_time_s'] / peer_time:.3f} | "
            f"{row['integrator_steps']:,} | {row['derivative_evaluations']:,} | "
            f"{switches[0]:,} / {switches[1]:,} | {row['max_e1_deviation_deg']:.2e} |")
    return lines


def _cost_lines(results: dict) -> list[str]:
    lines = []
    loop = results.get("loop_derivative")
    if loop:
        lines.append(f"One derivative evaluation of the whole closed loop: {loop['loop_us']:.1f} us, "
                     f"{loop['ratio']:.1f} times one of the MultibodyPlant alone "
                     f"({loop['plant_us']:.1f} us).")
        parts = loop.get("parts")
        if parts:
            lines.append(
                f"What each part adds to one evaluation (the loop with and without it, "
                f"{parts['loop_us']:.1f} us in all): the saturated RISE law (Python) "
                f"{parts['law_us']:.1f} us, the friction {parts['friction_us']:.1f}, the "
                f"desired trajectory {parts['trajectory_us']:.1f}, the inertia shaping "
                f"{parts['shaping_us']:.1f} (Drake SymbolicVectorSystems, C++); the plant with "
                f"the saturation and constant inputs {parts['plant_and_saturation_us']:.1f}.")
    c = results["controller_cost"]
    lines.append(
        f"One controller evaluation: {c['sampled_us_per_sample']:.0f} us per 1 kHz sample "
        f"({100 * c['sampled_us_per_sample'] / c['budget_us']:.1f} % of the "
        f"{c['budget_us']:.0f} us budget); {c['continuous_us_per_evaluation']:.0f} us per "
        "continuous derivative and control evaluation.")
    sweep = results.get("sweep_throughput")
    if sweep:
        lines.append(
            f"Sweep throughput (`satrise-drake sweep` machinery, {sweep['runs']} runs of "
            f"{sweep['run_duration_s']:g} s, all three controllers): "
            f"{sweep['runs_per_minute_1']:.1f} runs per minute on 1 worker, "
            f"{sweep['runs_per_minute_2']:.1f} on 2, ratio {sweep['ratio']:.2f}.")
    return [line for text in lines for line in (text, "")]


def markdown(results: dict, previous: dict | None = None) -> str:
    m = results["machine"]
    lines = [
        (f"# Benchmark: the {results['scenario']} scenario "
         f"({results['duration_s']:g} s, saturated RISE)"),
        "",
        (f"Machine: {m['cpu']}, {m['cores']} cores; {m['system']}; Python {m['python']}, "
         f"Drake {m['drake']}, numpy {m['numpy']}, scipy {m['scipy']}. "
         f"Measured {results['date']} in one run of `python -m satrise_drake.bench` "
         f"({results['bench_wall_time_s']:.0f} s)."),
        "",
        ("Accuracy: the largest deviation of e1 on the 1 ms grid from a tight-tolerance run of "
         "the same equations (continuous: witness form at accuracy 1e-6, switch resolution "
         "1e-5 s; sampled and hardware: plant at accuracy 1e-8). Time ratio: wall time over "
         "the matched peer's (< 1 is faster)."),
        "",
        *_variant_table(results),
        "",
        *_cost_lines(results),
        *(arm_table(results["arm"]) if results.get("arm") else []),
        "Targets: " + "; ".join(
            f"{t['name']}: {t['measured']:.2f} against {t['target']:g} "
            f"({'met' if t['met'] else 'not met'})" for t in results["targets"]) + ".",
        "",
    ]
    if previous:
        lines += [
            f"## Before: {previous.get('label', 'the previous run')} ({previous['date']})",
            "",
            *_variant_table(previous),
            "",
            *_cost_lines(previous),
        ]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m satrise_drake.bench",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper-experiment")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated seconds (default: the scenario's, 30 s)")
    parser.add_argument("--no-sweep", action="store_true",
                        help="skip the sweep throughput line (1 and 2 Dask workers)")
    parser.add_argument("--arm", default="panda",
                        help="the published arm's scenario of the many-joint lines (default "
                             "panda, from example-robot-data; '' for none)")
    parser.add_argument("--out", default=DEFAULT_OUT, type=Path,
                        help="directory of results.json, results.md and the stored references "
                             f"(default {DEFAULT_OUT}, under the working directory; the "
                             "documentation's are docs/results/bench)")
    parser.add_argument("--previous", default=None,
                        help="an earlier results.json to set beside this run's table "
                             f"(default: {PREVIOUS} in --out, measured before the loop was "
                             "made fast, if there); '' for none")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
        if args.duration is not None:
            if not args.duration > 0:
                raise ValueError(f"--duration must be positive; got {args.duration}")
            scenario.duration_s = args.duration
        arm_scenario = load_scenario(args.arm) if args.arm else None
        if arm_scenario is not None and "example-robot-data" not in installed_packages() \
                and "example-robot-data" in arm_scenario.model:
            raise ValueError("the arm lines need example-robot-data (pip install "
                             "'satrise-drake[bench]'), or pass --arm ''")
        import scipy  # noqa: F401  (the peer's solver)
        if not args.no_sweep:
            try:
                import dask.distributed  # noqa: F401  (the sweep throughput line)
            except ImportError:
                raise ValueError("the sweep throughput line needs dask.distributed: pip "
                                 "install 'satrise-drake[studies]', or pass --no-sweep") from None
    except (ValueError, ImportError) as error:
        print(f"satrise-drake bench: {error}", file=sys.stderr)
        return 2
    start = time.perf_counter()

    def log(text):
        print(text, flush=True)

    references = {family: reference_e1(scenario, family, args.out, log=log)
                  for family in sorted(set(DRAKE_VARIANTS.values()))}
    variants = []
    for variant, family in DRAKE_VARIANTS.items():
        log(f"variant {variant} ...")
        variants.append(measure_drake(scenario, variant, references[family]))
        log(f"  {variants[-1].wall_time_s:.1f} s, deviation "
            f"{variants[-1].max_e1_deviation_deg:.3g} deg")
    log("variant peer, loosest tolerance first, until its deviation <= the witness variant's")
    peer, ladder = measure_peer(scenario, references["continuous"],
                                variants[0].max_e1_deviation_deg, log=log)
    variants.append(peer)
    log("per-evaluation costs ...")
    loop_cost = loop_derivative_cost_us(scenario)
    loop_cost["parts"] = loop_breakdown_us(scenario)
    arm = None
    if arm_scenario is not None:
        log(f"the {arm_scenario.num_joints}-joint lines ({arm_scenario.name}) ...")
        # As long as the paper's lines, at most ARM_DURATION_S (a short benchmark stays short).
        arm = arm_lines(arm_scenario, min(ARM_DURATION_S, scenario.duration_s))
    rows = [v.to_dict() for v in variants]
    by_name = {row["variant"]: row for row in rows}
    targets = [
        {"name": "witness speed-up over the matched peer",
         "measured": peer.wall_time_s / by_name["witness"]["wall_time_s"], "target": 4.0},
        {"name": "loop derivative / MultibodyPlant derivative (at most)",
         "measured": loop_cost["ratio"], "target": 4.0, "at_most": True},
        {"name": "sampled real-time factor", "measured": by_name["sampled"]["real_time_factor"],
         "target": 25.0},
        {"name": "hardware real-time factor", "measured": by_name["hardware"]["real_time_factor"],
         "target": 25.0},
        {"name": "sampled speed-up over the matched peer",
         "measured": peer.wall_time_s / by_name["sampled"]["wall_time_s"], "target": 25.0},
    ]
    if arm is not None:
        targets += arm_targets(arm)
    for target in targets:
        target["met"] = bool(target["measured"] <= target["target"] if target.get("at_most")
                             else target["measured"] >= target["target"])
    results = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": machine(),
        "scenario": scenario.name,
        "duration_s": scenario.duration_s,
        "variants": rows,
        "peer_ladder": [m.to_dict() for m in ladder if m is not peer],
        "peer_matched": peer.max_e1_deviation_deg <= variants[0].max_e1_deviation_deg,
        "peer_wall_time_s": peer.wall_time_s,
        "loop_derivative": loop_cost,
        "controller_cost": controller_cost_us(scenario),
        "sweep_throughput": None if args.no_sweep else sweep_throughput(args.scenario),
        "arm": arm,
        "targets": targets,
        "bench_wall_time_s": time.perf_counter() - start,
    }
    previous_path = args.out / PREVIOUS if args.previous is None else Path(args.previous)
    previous = (json.loads(previous_path.read_text())
                if args.previous != "" and previous_path.is_file() else None)
    text = markdown(results, previous)
    # Two files in a folder that holds others (the references, the earlier results): each
    # replaced at once, results.json last.
    atomic_write_text(os.path.join(args.out, "results.md"), text)
    atomic_write_text(os.path.join(args.out, "results.json"),
                      json.dumps(results, indent=2, allow_nan=True) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
