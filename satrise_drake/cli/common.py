"""What the commands share: the parser, argument types, progress bars, the options every
simulating command has, and the scenario a command's options make."""

from __future__ import annotations

import argparse
import math
import re
import sys

import yaml

from satrise_drake.assembly.driver import DEFAULT_LCM_URL
from satrise_drake.assembly.limits import LIMITS, Limits
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER, controller_names
from satrise_drake.assembly.scenario import (
    DEFAULT_SCENARIO,
    Scenario,
    apply_overrides,
    load_gains_file,
    load_scenario,
    shipped_scenarios,
)
from satrise_drake.assembly.yaml_files import yaml_value
from satrise_drake.cli.prog import PROG
from satrise_drake.lab.drive import DriveSettings
from satrise_drake.lab.messages import check_channel, check_lcm_url


class _TerminalBar:
    """A one-line bar on a terminal's stderr; silent elsewhere."""

    def __init__(self, stream=None, width: int = 30):
        stream = sys.stderr if stream is None else stream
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

    def __init__(self, what: str = "runs", stream=None, width: int = 30):
        super().__init__(stream, width)
        self._what = what

    def __call__(self, done: int, total: int) -> None:
        if total:
            self._draw(done / total, f"{done} / {total} {self._what}")


def info(message: str) -> None:
    """One line on stderr, prefixed with the command's name."""
    print(f"{PROG}: {message}", file=sys.stderr)


# ----- argument types ----------------------------------------------------------------------


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1: {text!r}")
    return value


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
    return value


def window_size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"(\d{2,5})x(\d{2,5})", text.strip())
    if not match or not all(100 <= int(v) <= 16384 for v in match.groups()):
        raise argparse.ArgumentTypeError(f"not WIDTHxHEIGHT in pixels, each 100 to 16384: "
                                         f"{text!r}")
    return int(match.group(1)), int(match.group(2))


def fps(text: str) -> float:
    value = positive_float(text)
    if value > LIMITS.fps:
        raise argparse.ArgumentTypeError(f"at most {LIMITS.fps:g} frames per second: {text!r}")
    return value


def override(text: str) -> tuple[str, object]:
    """``PATH=VALUE``: a scenario field by its dotted path, the value in YAML."""
    path, sep, value = text.partition("=")
    if not sep or not re.fullmatch(r"[A-Za-z_][\w-]*(\.[A-Za-z_][\w-]*)*", path.strip()):
        raise argparse.ArgumentTypeError(f"not PATH=VALUE (a dotted scenario field and a YAML "
                                         f"value): {text[:80]!r}")
    try:
        parsed = yaml_value(value) if value.strip() else None
    except yaml.YAMLError:
        raise argparse.ArgumentTypeError(f"the value of {path.strip()} is not YAML: "
                                         f"{value[:60]!r}") from None
    return path.strip(), parsed


def yaml_text(value) -> str:
    """``value`` (an ``override``'s) as YAML text that ``override`` reads back to it: an
    infinity as ``.inf`` (JSON would write ``Infinity``, which YAML reads as a string)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=10 ** 9)
    return text.removesuffix("\n...\n").strip()


# ----- options ---------------------------------------------------------------------------


def scenario_option(command, *, many: bool = False) -> None:
    shipped = ", ".join(shipped_scenarios())
    if many:
        command.add_argument("--scenario", nargs="+", default=[DEFAULT_SCENARIO],
                             metavar="NAME_OR_FILE",
                             help="one or more scenarios; the objective sums over them")
    else:
        command.add_argument("--scenario", default=DEFAULT_SCENARIO, metavar="NAME_OR_FILE",
                             help=f"shipped scenario name or YAML file (default "
                                  f"{DEFAULT_SCENARIO}; shipped: {shipped})")


def controller_option(command, *, required: bool = False, choices=None) -> None:
    names = controller_names() if choices is None else choices
    if required:
        command.add_argument("--controller", required=True, choices=names)
    else:
        command.add_argument("--controller", default=DEFAULT_CONTROLLER, choices=names,
                             help=f"controller name (default {DEFAULT_CONTROLLER})")


def scenario_changes(command) -> None:
    """``--gains FILE`` and ``--set PATH=VALUE``: what a command changes of its scenario."""
    command.add_argument("--gains", metavar="FILE",
                         help="a gains file (as `tune` and `design` write) applied to the "
                              "scenario")
    command.add_argument("--set", type=override, action="append", default=[],
                         metavar="PATH=VALUE",
                         help="set a scenario field, e.g. "
                              "controllers.saturated-rise.sign_mode=plain (repeatable)")


def run_window(command, default_duration: float | None = None) -> None:
    command.add_argument("--duration", type=positive_float, default=default_duration,
                         metavar="S", help="simulated time [s] (default: "
                         + (f"{default_duration:g}" if default_duration else "the scenario's")
                         + ")")
    command.add_argument("--steady-from", type=finite_float, metavar="S",
                         help="steady state from this time [s] (default: the scenario's); it "
                              "must start within the run")


def max_duration(command) -> None:
    command.add_argument("--max-duration", type=positive_float, default=LIMITS.duration_s,
                         metavar="S", help=f"refuse runs longer than this [s] (default "
                                           f"{LIMITS.duration_s:g})")


def cluster_options(command) -> None:
    max_duration(command)
    command.add_argument("--max-runs", type=positive_int, default=LIMITS.study_runs,
                         metavar="N", help=f"refuse a study of more runs (default "
                                           f"{LIMITS.study_runs:,})")
    command.add_argument("--scheduler", metavar="ADDRESS",
                         help="an existing Dask scheduler (tcp://host:port); default: a "
                              "LocalCluster started and stopped by this command")
    command.add_argument("--workers", type=positive_int, metavar="N",
                         help="LocalCluster worker processes (default: one per core)")
    quiet(command)


def out_option(command, what: str = "output folder") -> None:
    command.add_argument("--out", required=True, metavar="DIR", help=what)


def quiet(command) -> None:
    command.add_argument("--quiet", action="store_true", help="no progress output")


def lcm_options(command) -> None:
    """Where a robot and its controller meet: the LCM URL, the channels, the period."""
    command.add_argument("--lcm-url", default=None, metavar="URL",
                         help=f"the LCM URL (default {DEFAULT_LCM_URL}: UDP multicast on this "
                              "machine; memq:// within one process)")
    command.add_argument("--status-channel", default=None, metavar="NAME",
                         help="the status channel (default the driver's: IIWA_STATUS, or "
                              "PANDA_STATUS for driver.messages: panda)")
    command.add_argument("--command-channel", default=None, metavar="NAME",
                         help="the command channel (default the driver's: IIWA_COMMAND, or "
                              "PANDA_COMMAND)")
    command.add_argument("--period", type=positive_float, default=None, metavar="S",
                         help="the control period [s] when the scenario has none (default "
                              "0.001)")


def lcm_settings(args, scenario: Scenario, url: str | None = None):
    """``lab.drive.DriveSettings`` of the LCM options (``url`` when they give none; the
    channels of ``scenario``'s driver where they give none)."""
    status, command = scenario.driver.channels()
    return DriveSettings(lcm_url=check_lcm_url(_given(args.lcm_url, url or DEFAULT_LCM_URL)),
                         channels=(check_channel(_given(args.status_channel, status), "status"),
                                   check_channel(_given(args.command_channel, command),
                                                 "command")))


def _given(value, default):
    """An option's value as given (an empty one too), else ``default``."""
    return default if value is None else value


def with_period(args, scenario: Scenario) -> Scenario:
    """``scenario`` with ``--period`` as its control period, or 1 ms if it has none."""
    if args.period is not None:
        return apply_overrides(scenario, {"control_period_s": args.period})
    if scenario.control_period_s <= 0:
        return apply_overrides(scenario, {"control_period_s": 0.001})
    return scenario


# ----- the parser and the limits ---------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block) and exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def make_parser(modules) -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="The saturated RISE controller (Fischer et al., "
                                            "TAC 2014) in Drake.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in modules:
        module.add_parser(commands).set_defaults(run=module.run)
    return parser


def reset_limits() -> None:
    vars(LIMITS).update(vars(Limits()))  # the defaults, whatever an earlier call here set


def apply_limits(args) -> None:
    if getattr(args, "max_duration", None):
        LIMITS.duration_s = args.max_duration
    if getattr(args, "max_runs", None):
        LIMITS.study_runs = args.max_runs


# ----- the scenario of a command -----------------------------------------------------------


def nested(path: str, value) -> dict:
    """``{"a": {"b": value}}`` of ``"a.b"``."""
    out = value
    for name in reversed(path.split(".")):
        out = {name: out}
    return out


def merge(into: dict, more: dict) -> dict:
    for key, value in more.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            merge(into[key], value)
        else:
            into[key] = value
    return into


def scenario_of(args, name: str | None = None, *, window: bool = True) -> Scenario:
    """The scenario a command's options give: ``--scenario`` (or ``name``), with ``--gains``
    and ``--set`` applied, and (``window``) ``--duration`` and ``--steady-from`` where the
    command has them (``with_window`` applies them later)."""
    scenario = load_scenario(name or args.scenario)
    changes: dict = {}
    if getattr(args, "gains", None):
        merge(changes, load_gains_file(args.gains))
    for path, value in getattr(args, "set", None) or []:
        merge(changes, nested(path, value))
    if changes:
        scenario = apply_overrides(scenario, changes)
    return with_window(args, scenario) if window else scenario


def with_window(args, scenario: Scenario) -> Scenario:
    """``scenario`` with the command's ``--duration`` and ``--steady-from``, if it has them."""
    if hasattr(args, "duration") or hasattr(args, "steady_from"):
        scenario = scenario.with_run_window(getattr(args, "duration", None),
                                            getattr(args, "steady_from", None))
    return scenario
