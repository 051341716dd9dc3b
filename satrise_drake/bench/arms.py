"""The benchmark's lines for a published arm (the 7-joint Panda): the closed loop continuous
and sampled at 1 kHz, the controller's cost per sample, and the floor under them (the arm's
``MultibodyPlant`` integrated alone, its torque held every millisecond)."""

from __future__ import annotations

import copy
import math
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from satrise_drake.assembly.scenario import Scenario, apply_overrides
from satrise_drake.bench.costs import controller_cost_us
from satrise_drake.runs.simulate import configure_simulator, simulate

# Simulated seconds of each line (the arm starts at rest on its trajectory: no transient).
ARM_DURATION_S = 4.0


def _run_line(scenario: Scenario, label: str, settings: str) -> dict:
    run = simulate(scenario)
    s = run.summary
    return {"variant": label, "settings": settings, "wall_time_s": s.wall_time_s,
            "real_time_factor": s.real_time_factor,
            "integrator_steps": run.stats["integrator_steps"],
            "derivative_evaluations": run.stats["derivative_evaluations"],
            "switch_events": sum(s.sign_switch_events or []),
            "max_rms_error_deg": max(s.rms_error_deg), "all_finite": s.all_finite}


def plant_floor(scenario: Scenario, period_s: float = 1e-3) -> dict:
    """The arm's plant alone with a held zero torque, integrated as the scenario integrates
    (gravity on: it falls from the initial pose): what a 1 kHz loop can run at most."""
    builder = DiagramBuilder()
    plant = scenario.load_arm(builder)
    n = plant.num_velocities()
    hold = builder.AddSystem(ZeroOrderHold(period_s, n))
    builder.Connect(builder.AddSystem(ConstantVectorSource(np.zeros(n))).get_output_port(),
                    hold.get_input_port())
    builder.Connect(hold.get_output_port(), plant.get_actuation_input_port())
    simulator = configure_simulator(Simulator(builder.Build()), scenario.simulation)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()),
                       np.radians(scenario.initial_position_deg))
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration_s)
    wall = time.perf_counter() - start
    integrator = simulator.get_integrator()
    return {"variant": "plant floor", "settings": f"the plant alone, torque held every "
            f"{period_s * 1e3:g} ms", "wall_time_s": wall,
            "real_time_factor": scenario.duration_s / wall,
            "integrator_steps": integrator.get_num_steps_taken(),
            "derivative_evaluations": integrator.get_num_derivative_evaluations(),
            "switch_events": 0, "max_rms_error_deg": float("nan"), "all_finite": True}


def arm_lines(scenario: Scenario, duration_s: float = ARM_DURATION_S) -> dict:
    """The lines of ``scenario`` (a published arm's): continuous at its switch resolution
    and at the default 0.1 ms, sampled at 1 kHz, the plant floor, the controller's cost."""
    base = scenario.with_run_window(duration_s, duration_s / 2)
    resolution = base.simulation.switch_resolution_s
    fine = copy.deepcopy(base)
    fine.simulation.switch_resolution_s = 1e-4
    sampled = apply_overrides(base, {"control_period_s": 1e-3})
    lines = [
        _run_line(base, "continuous", f"witness, switch resolution {resolution:g} s (the "
                                      "scenario's)"),
        _run_line(fine, "continuous, fine", "witness, switch resolution 0.0001 s"),
        _run_line(sampled, "sampled", "1 kHz, trapezoidal rule, torque held"),
        plant_floor(sampled),
    ]
    return {"scenario": scenario.name, "joints": scenario.num_joints,
            "duration_s": duration_s, "lines": lines,
            "controller_cost": controller_cost_us(base)}


def arm_targets(arm: dict) -> list[dict]:
    """Issue #22's targets on an idle machine (the lines say what limits them)."""
    by_name = {line["variant"]: line for line in arm["lines"]}
    return [
        {"name": f"{arm['joints']}-joint sampled real-time factor",
         "measured": by_name["sampled"]["real_time_factor"], "target": 10.0},
        {"name": f"{arm['joints']}-joint controller sample [us] (at most)",
         "measured": arm["controller_cost"]["sampled_us_per_sample"], "target": 100.0,
         "at_most": True},
        {"name": f"{arm['joints']}-joint continuous real-time factor",
         "measured": by_name["continuous"]["real_time_factor"], "target": 0.5},
    ]


def arm_table(arm: dict) -> list[str]:
    lines = [(f"## {arm['joints']} joints: the `{arm['scenario']}` scenario "
              f"({arm['duration_s']:g} s, saturated RISE)"), "",
             ("| line | settings | wall [s] | real-time factor | steps | derivative "
              "evaluations | switch events | largest steady-state RMS error [deg] |"),
             "|---|---|---|---|---|---|---|---|"]
    for row in arm["lines"]:
        error = row["max_rms_error_deg"]
        lines.append(f"| {row['variant']} | {row['settings']} | {row['wall_time_s']:.1f} | "
                     f"{row['real_time_factor']:.2f} | {row['integrator_steps']:,} | "
                     f"{row['derivative_evaluations']:,} | {row['switch_events']:,} | "
                     f"{'-' if math.isnan(error) else format(error, '.2e')} |")
    c = arm["controller_cost"]
    lines += ["", (f"One controller evaluation on {arm['joints']} joints: "
                   f"{c['sampled_us_per_sample']:.0f} us per 1 kHz sample; "
                   f"{c['continuous_us_per_evaluation']:.0f} us per continuous derivative and "
                   "control evaluation."), ""]
    return lines
