import os
import signal

os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_configure(config):
    """A test run started in the background by a shell (``pytest &`` in a script) inherits
    SIGINT ignored, and so would every command the tests start: the tests that interrupt a
    command would then test nothing (a command that ignores the interrupt and finishes looks
    like one that finished first). SIGINT is taken back, so the commands get Python's own."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
