"""``satrise-drake robot``: a scenario's arm simulated in wall-clock time behind Drake's
driver messages, standing in for a robot (``lab.robot``)."""

from __future__ import annotations

import json
import sys

from satrise_drake.assembly.limits import check_duration
from satrise_drake.cli.common import (
    info,
    lcm_options,
    lcm_settings,
    max_duration,
    positive_float,
    quiet,
    scenario_changes,
    scenario_of,
    scenario_option,
    with_period,
)
from satrise_drake.lab.robot import run_robot
from satrise_drake.outputs.files import atomic_write_text, check_replaceable_file


def add_parser(commands):
    command = commands.add_parser(
        "robot", help="a scenario's arm in wall-clock time behind Drake's driver messages")
    scenario_option(command)
    scenario_changes(command)
    max_duration(command)
    lcm_options(command)
    command.add_argument("--hold-off", type=positive_float, default=None, metavar="S",
                         help="with no command for this long, apply zero torque (default the "
                              "driver's hold_off_periods status periods)")
    command.add_argument("--duration", type=positive_float, default=None, metavar="S",
                         help="stop after this much of the robot's time (default: run until "
                              "interrupted)")
    command.add_argument("--report", metavar="FILE.json", default=None,
                         help="write what the robot did (commands fresh, stale, refused, "
                              "held off) to this file when it stops")
    quiet(command)
    return command


def _robot_report(path: str) -> bool:
    """Whether ``path`` is a report ``robot`` wrote."""
    try:
        with open(path) as f:
            return json.load(f).get("written_by") == "satrise-drake robot"
    except (OSError, ValueError, AttributeError):
        return False


def run(args) -> int:
    report_path = (check_replaceable_file(args.report, "report file", _robot_report)
                   if args.report else None)
    scenario = with_period(args, scenario_of(args, window=False))
    settings = lcm_settings(args, scenario)
    driver = scenario.driver
    status, command = settings.channels

    def ready() -> None:
        gravity = ("compensating gravity" if driver.gravity_compensation
                   else "without gravity compensation")
        print(f"robot: ready: {scenario.num_joints} joints, {driver.messages} messages, "
              f"{gravity}, status every "
              f"{driver.status_period_s(scenario.control_period_s) * 1e3:g} ms on "
              f"{settings.lcm_url} {status!r}, commands on {command!r}", flush=True)

    def change(t: float, what: str) -> None:
        if not args.quiet or what != "commanded":
            text = ("no command: applying zero torque" if what == "zero torque" else what)
            print(f"robot: {text} from t = {t:.3f} s", file=sys.stderr, flush=True)

    report = run_robot(scenario, lcm_url=settings.lcm_url, channels=settings.channels,
                       hold_off_s=args.hold_off,
                       duration_s=(check_duration(args.duration, "the robot's --duration")
                                   if args.duration else float("inf")),
                       on_ready=ready, on_change=change)
    if report_path:
        atomic_write_text(report_path, json.dumps(report.to_dict(), indent=2) + "\n")
    info(f"robot: stopped ({report.stopped}) at t = {report.duration_s:.3f} s: "
         f"{report.fresh} fresh and {report.stale} stale commands applied, "
         f"{report.held_off} periods held off, {report.rejected} refused, "
         f"{report.refused_datagrams} datagrams refused, "
         f"{report.clamped} clamped; real-time factor {report.real_time_factor:.3f}")
    return 0
