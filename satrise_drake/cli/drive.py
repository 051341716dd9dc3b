"""``satrise-drake drive``: a registered controller, sampled, driving a robot over Drake's
driver messages in wall-clock time (``lab.drive``); ``--with-robot`` starts the robot side
as a child process for trying it on one machine."""

from __future__ import annotations

import collections
import contextlib
import ctypes
import dataclasses
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass

from satrise_drake.cli.common import (
    ProgressBar,
    controller_option,
    info,
    lcm_options,
    lcm_settings,
    max_duration,
    out_option,
    positive_float,
    quiet,
    run_window,
    scenario_changes,
    scenario_of,
    scenario_option,
    with_period,
    yaml_text,
)
from satrise_drake.lab.drive import START_MODES, RobotLost, drive
from satrise_drake.lab.lcm_log import written_by_drive
from satrise_drake.lab.lockstep import lockstep
from satrise_drake.lab.replay import replay
from satrise_drake.outputs.files import (
    check_output_path,
    check_replaceable_file,
    output_lock,
    place_file,
)
from satrise_drake.outputs.report import write_run
from satrise_drake.outputs.timing import write_timing

# How long a stopped robot child may take to write its report and exit [s].
CHILD_EXIT_S = 30.0


def add_parser(commands):
    command = commands.add_parser(
        "drive", help="a controller driving a robot over Drake's driver messages (LCM)")
    scenario_option(command)
    controller_option(command)
    run_window(command)
    max_duration(command)
    scenario_changes(command)
    lcm_options(command)
    command.add_argument("--watchdog", type=positive_float, default=None, metavar="S",
                         help="stop (zero torque, exit 1) when no status came for this long "
                              "(default the driver's watchdog_periods status periods)")
    command.add_argument("--start", choices=START_MODES, default="check",
                         help="a robot not at the run's start pose: refuse the run (check, "
                              "the default) or start the trajectory from the measured pose")
    command.add_argument("--start-tolerance", type=positive_float, default=None,
                         metavar="DEG", help="how far from the start pose a joint may be "
                                             "(default 2 deg)")
    command.add_argument("--lcm-log", metavar="FILE", default=None,
                         help="record every status received and command sent to this LCM log")
    command.add_argument("--replay", metavar="FILE", default=None,
                         help="no robot: replay the LCM log of an earlier run (--lcm-log) "
                              "through the controller into the reports, checking its commands")
    command.add_argument("--lockstep", action="store_true",
                         help="no wall clock: the robot side and the controller in one process, "
                              "in turn, each command applied one period after its status")
    command.add_argument("--with-robot", action="store_true",
                         help="start the robot side (satrise-drake robot) as a child process on "
                              "a private LCM port, and stop it after")
    out_option(command)
    quiet(command)
    return command


@dataclass
class RobotChild:
    """The robot side started by ``--with-robot``, and the last lines it wrote."""

    process: subprocess.Popen
    last_lines: collections.deque


@contextlib.contextmanager
def robot_child(args, url: str, report: str):
    """``satrise-drake robot`` for the same scenario as a child process on ``url``; stopped
    (SIGTERM, which it takes as an interrupt: it writes ``report`` and exits) when the block
    ends. Not SIGINT: a ``drive`` started in the background by a shell has SIGINT ignored,
    and so would its child."""
    command = [sys.executable, "-m", "satrise_drake.cli", "robot", "--scenario", args.scenario,
               "--lcm-url", url, "--report", report, "--quiet"]
    for flag, value in (("--status-channel", args.status_channel),
                        ("--command-channel", args.command_channel)):
        if value is not None:
            command += [flag, value]
    for path, value in getattr(args, "set", None) or []:
        command += ["--set", f"{path}={yaml_text(value)}"]
    if args.period is not None:
        command += ["--period", repr(args.period)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, errors="replace",
                               preexec_fn=_dies_with(os.getpid()))  # noqa: PLW1509 (see it)
    child = RobotChild(process, collections.deque(maxlen=5))
    # Its standard error read as it comes (a pipe left unread would stop a robot that says
    # much, its hold-offs on a loaded machine), the last lines kept for an error's detail.
    threading.Thread(target=lambda: child.last_lines.extend(
        line.rstrip("\n") for line in process.stderr), daemon=True).start()
    try:
        yield child
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=CHILD_EXIT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _dies_with(parent: int):
    """What the robot child runs before it starts (between fork and exec, so only a bound C
    call and ``getppid``: nothing that takes a lock): the kernel sends it SIGTERM when its
    parent dies, also by kill -9 (Linux's ``PR_SET_PDEATHSIG``; elsewhere nothing), and it
    ends at once if the parent died already."""
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None

    def arm() -> None:
        prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:
            os._exit(1)
    return arm


def private_url() -> str:
    """A multicast group and port of this machine's loopback for one robot and controller."""
    rng = random.SystemRandom()
    return (f"udpm://239.{rng.randint(200, 254)}.{rng.randint(1, 254)}.{rng.randint(1, 254)}:"
            f"{rng.randint(20000, 60000)}?ttl=0")


def run(args) -> int:
    if args.replay:
        return run_replay(args)
    if args.lockstep:
        return run_lockstep(args)
    out = check_output_path(args.out)
    log_file = (check_replaceable_file(args.lcm_log, "LCM log file", written_by_drive)
                if args.lcm_log else "")
    scenario = with_period(args, scenario_of(args))
    settings = lcm_settings(args, scenario, private_url() if args.with_robot else None)
    settings.watchdog_s, settings.start = args.watchdog, args.start
    if args.start_tolerance is not None:
        settings.start_tolerance_deg = args.start_tolerance
    robot = None
    with output_lock(out), tempfile.TemporaryDirectory() as scratch:
        report = os.path.join(scratch, "robot.json")
        # The log is written in the scratch folder (a name Drake's file:// URL can take) and
        # put in place when the run ends, however it ends: a user's file is never touched.
        settings.lcm_log = os.path.join(scratch, "run.lcmlog") if log_file else ""
        with (robot_child(args, settings.lcm_url, report) if args.with_robot
              else contextlib.nullcontext()) as child:
            try:
                result = drive(scenario, args.controller, settings,
                               progress=None if args.quiet else ProgressBar())
            except RobotLost as lost:
                info(f"error: {lost}{child_detail(child)}")
                return 1
            if log_file:  # the run's log, however the run ended
                place_file(settings.lcm_log, log_file)
            # Before the block stops the robot child: had it ended on its own?
            detail = child_detail(child)
        if args.with_robot and os.path.isfile(report):
            with open(report) as f:
                robot = json.load(f)
        elif args.with_robot:
            code = child.process.returncode
            tail = [line for line in child.last_lines if line.strip()]
            info(f"note: the robot child wrote no report (exit {code}"
                 + (f": {tail[-1][:160]})" if tail else ")") + "; timing.json has no robot part")
        stop = result.stop
        connection = {"lcm_url": settings.lcm_url, "status_channel": settings.channels[0],
                      "command_channel": settings.channels[1], "lcm_log": log_file or None,
                      "driver": dataclasses.asdict(scenario.driver),
                      "started_from_measured_pose": result.started_from_measured}
        written = f"; wrote {args.out}" if result.run.stats["samples"] else ""
        if written:
            write_run(result.run, out, scenario.torque_limits_nm,
                      extra=lambda folder: write_timing(folder, result.timing, robot,
                                                        connection, stop.to_dict()))
    print(json.dumps(result.run.summary.to_dict(), indent=2))
    t = result.timing.summary()
    if not args.quiet and t["samples"] > 1:
        info(f"{t['samples']} samples; status period median "
             f"{1e3 * t['status_period_s']['median']:.3f} ms, p99 "
             f"{1e3 * t['status_period_s']['p99']:.3f} ms; status to command median "
             f"{1e3 * t['status_to_command_s']['median']:.3f} ms, p99 "
             f"{1e3 * t['status_to_command_s']['p99']:.3f} ms; {t['missed_statuses']} missed"
             + (f"; the robot applied {robot['stale']} stale commands of "
                f"{robot['fresh'] + robot['stale']}" if robot else "") + written)
    if stop.reason == "interrupted":
        info(f"drive: {stop.detail}; sent zero torque{written}")
        return 130
    if stop.fault:
        info(f"error: {stop.detail}; sent zero torque and stopped{detail}{written}")
        return 1
    return 0


def child_detail(child) -> str:
    """How the robot child ended, if it did (its last line), for an error's line."""
    if child is None or child.process.poll() is None:
        return ""
    tail = [line for line in child.last_lines if line.strip()]
    return f" (the robot exited {child.process.returncode}" + (
        f": {tail[-1][:160]})" if tail else ")")


def refuse_live_options(args, why: str) -> None:
    """One line for an option of a live run given to a run without a robot (``why``)."""
    for flag, given in (("--with-robot", args.with_robot), ("--lcm-log", args.lcm_log),
                        ("--watchdog", args.watchdog is not None),
                        ("--start", args.start != "check"),
                        ("--start-tolerance", args.start_tolerance is not None)):
        if given:
            raise ValueError(f"{why}: {flag} does not apply")


def run_replay(args) -> int:
    """``drive --replay FILE``: the reports of a recorded run, without LCM."""
    refuse_live_options(args, "--replay reads a recorded run")
    path = args.replay
    out = check_output_path(args.out)
    scenario = with_period(args, scenario_of(args))
    settings = lcm_settings(args, scenario)
    with output_lock(out):
        result = replay(scenario, args.controller, path, channels=settings.channels,
                        duration_s=scenario.duration_s)
        write_run(result.run, out, scenario.torque_limits_nm, extra=lambda folder: write_timing(
            folder, result.timing, None, {
                "replayed_from": os.path.abspath(path),
                "status_channel": settings.channels[0],
                "command_channel": settings.channels[1],
                "commands_compared": result.commands_compared,
                "log_cut_at_byte": result.cut_at_byte,
                "max_command_difference_nm": result.max_command_difference_nm}))
    print(json.dumps(result.run.summary.to_dict(), indent=2))
    if result.cut_at_byte is not None:
        info(f"note: the log ends inside an event at byte {result.cut_at_byte} (its writer "
             f"was stopped): replayed every whole event before it")
    if not args.quiet:
        info(f"replayed {result.run.stats['samples']} statuses; {result.commands_compared} "
             f"commands compared, the largest difference {result.max_command_difference_nm:.3g} "
             f"N m; wrote {args.out}")
    return 0


def run_lockstep(args) -> int:
    """``drive --lockstep``: the driven run's structure without the wall clock."""
    refuse_live_options(args, "--lockstep runs without LCM's clock")
    out = check_output_path(args.out)
    scenario = with_period(args, scenario_of(args))
    with output_lock(out):
        run = lockstep(scenario, args.controller)
        write_run(run, out, scenario.torque_limits_nm)
    print(json.dumps(run.summary.to_dict(), indent=2))
    if not args.quiet:
        info(f"{run.stats['samples']} samples in lockstep; wrote {args.out}")
    if run.failure:
        info(f"error: {run.failure} (summary says all_finite: false)")
        return 1
    return 0
