"""``satrise-drake design``: saturated RISE gains proposed for a scenario's arm."""

from __future__ import annotations

from satrise_drake.cli.common import (
    RunCounter,
    finite_float,
    info,
    out_option,
    positive_float,
    quiet,
    scenario_changes,
    scenario_of,
    scenario_option,
)
from satrise_drake.outputs.design import write_design
from satrise_drake.outputs.files import check_output_path, output_lock
from satrise_drake.outputs.numbers import significant
from satrise_drake.runs.design import DesignSettings, design


def add_parser(commands):
    command = commands.add_parser(
        "design", help="saturated RISE gains for a scenario's arm, from its model and limits")
    scenario_option(command)
    scenario_changes(command)
    command.add_argument("--phase-margin", type=positive_float, default=25.0,
                         help="phase margin of each joint's linear loop [deg] (default 25)")
    command.add_argument("--bandwidth", type=positive_float, nargs="+", default=[],
                         metavar="RAD_S",
                         help="the crossover per joint instead [rad/s], one per joint")
    command.add_argument("--without-conditions", action="store_true",
                         help="do not narrow the loop to meet (24)'s conditions on alpha3 and "
                              "gamma2")
    command.add_argument("--max-crossover", type=positive_float, default=100.0,
                         help="no joint's loop crosses over above this [rad/s] (default 100)")
    command.add_argument("--torque-reserve", type=finite_float, default=0.05,
                         help="fraction of each torque limit kept out of the budget (default "
                              "0.05)")
    command.add_argument("--margin-points", type=int, default=3,
                         help="operating points of the diagram's margins check (default 3; 0: "
                              "none)")
    out_option(command)
    quiet(command)
    return command


def run(args) -> int:
    out = check_output_path(args.out)
    scenario = scenario_of(args, window=False)
    settings = DesignSettings(phase_margin_deg=args.phase_margin,
                              bandwidth_rad_s=list(args.bandwidth),
                              conditions=not args.without_conditions,
                              max_crossover_rad_s=args.max_crossover,
                              torque_reserve=args.torque_reserve,
                              margin_points=args.margin_points)
    with output_lock(out):
        result = design(scenario, settings,
                        progress=None if args.quiet else RunCounter("operating points"))
        path = write_design(result, out)
    g = result.gains
    for line in result.scenario.model_facts().notes:
        info(f"model: {line}")
    for i, name in enumerate(result.joint_names):
        print(f"{name}: gamma1 {g.gamma1[i]:.4g}, alpha1 {g.alpha1[i]:.4g}, alpha2 "
              f"{g.alpha2[i]:.4g}, alpha3 {g.alpha3[i]:.4g}, gamma2 {g.gamma2[i]:.4g}, beta "
              f"{g.beta[i]:.4g}; torque bound {result.torque_bound_nm[i]:.4g} of "
              f"{result.torque_limits_nm[i]:.4g} N m; crossover "
              f"{significant(result.joints[i].crossover_rad_s)} rad/s, phase margin "
              f"{significant(result.joints[i].phase_margin_deg)} deg")
    for line in result.notes:
        print(line)
    for line in result.unmet:
        print(f"not guaranteed: {line}")
    info(f"wrote {path}")
    return 0
