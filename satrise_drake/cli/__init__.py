"""The ``satrise-drake`` command: a thin layer over functions that return data.

Each command is a module of this package: its parser beside the function it calls
(``add_parser(commands)`` and ``run(args)``). ``main`` installs the signal handlers first and
only then imports the commands (Drake and the package, about a second): a SIGTERM or Ctrl-C
at any moment of the start-up ends the command as cleanly as later (exit 130, one line). An
interrupt that arrives while an output folder is put in place is held until it is, and is
then a success (exit 0, one line: the folder is whole).
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading

from satrise_drake.cli.prog import PROG

# The command modules, in the order of the help text.
COMMANDS = ("simulate", "compare", "robustness", "margins", "design", "zoo", "sweep", "tune",
            "region", "urdf", "screenshot", "scenarios", "robot", "drive")


def _terminate(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends a command as SIGINT does: nothing half-written


def _import_commands():
    """The command modules (Drake and the package), with SIGINT and SIGTERM held back while
    the extension modules load (an interrupt inside one leaves Python's import machinery
    with an ImportError, not a KeyboardInterrupt) and delivered as soon as they are in."""
    held = {signal.SIGINT, signal.SIGTERM}
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        common = importlib.import_module("satrise_drake.cli.common")
        modules = [importlib.import_module(f"satrise_drake.cli.{name}") for name in COMMANDS]
    finally:
        if main_thread:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, held)  # a held signal arrives here
    return common, modules


def main(argv: list[str] | None = None) -> int:
    """Runs one command; its exit code: 0, 1 (a run or a study failed), 2 (refused: one
    line naming the problem), 130 (interrupted)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    try:
        # After the handlers, by design: the commands import Drake (see the docstring).
        common, modules = _import_commands()
        common.reset_limits()
        parser = common.make_parser(modules)
        args = parser.parse_args(argv)
        common.apply_limits(args)
        return args.run(args)
    except ValueError as error:
        if _interrupted(error):
            # Raised while an interrupt unwound (a file writer closing mid-write, as
            # zipfile does): the interrupt is what happened.
            print(f"{PROG}: interrupted", file=sys.stderr)
            return 130
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    except ImportError as error:
        if "initialization failed" not in str(error):
            raise
        # An extension module's first import, cut by an interrupt (Python reports it so).
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except KeyboardInterrupt as interrupt:
        written = getattr(interrupt, "path", None)  # outputs.files.WrittenThenInterrupted
        if written:
            print(f"{PROG}: interrupted once {written} was written whole; stopped there",
                  file=sys.stderr)
            return 0
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


def _interrupted(error: BaseException) -> bool:
    """Whether an interrupt is among the exceptions ``error`` was raised while handling."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return True
        seen.add(id(error))
        error = error.__context__
    return False


__all__ = ["COMMANDS", "PROG", "main"]
